"""Voxel cone tracing (Crassin et al. 2011) on a dense mip-mapped 3D texture: registry name ``vct``."""
