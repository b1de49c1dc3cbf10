"""The ground under the feet: terrain profiles (`walktune.ground.terrain`)
and their symbolic form for the kernels (`walktune.plant.terrain`)."""
from walktune.ground.terrain import KINDS, MAX_STEPS, N_FOURIER, PROFILED_KINDS, STEP_WIDTH, Terrain, parse_terrain

__all__ = ["KINDS", "MAX_STEPS", "N_FOURIER", "PROFILED_KINDS", "STEP_WIDTH", "Terrain", "parse_terrain"]
