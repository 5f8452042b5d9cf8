"""GPU passes of voxel cone tracing: voxelize, inject, mipmap, trace, edge re-trace (one file each) on one grid."""
from .grid import VoxelGrid, grid_phase_offset, voxel_grid
from .inject import InjectPass
from .mipmap import MipmapPass
from .retrace import RetracePass
from .trace import TracePass
from .voxelize import VoxelizePass

__all__ = ["VoxelGrid", "voxel_grid", "grid_phase_offset", "VoxelizePass", "InjectPass", "MipmapPass", "TracePass",
           "RetracePass"]
