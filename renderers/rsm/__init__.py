"""Plain reflective shadow maps (Dachsbacher & Stamminger 2005): registry name ``rsm``."""
