"""The terrain's parameters in the kernels' P vector (numpy only, so that
the plant layout and the simulator's parameter vector load without
CasADi): the profile of `walktune.plant.terrain` as the entries "slope",
"profiled" and "terrain" (tp)."""
from __future__ import annotations

import numpy as np

from walktune.ground.terrain import MAX_STEPS, N_FOURIER, STEP_WIDTH, Terrain

__all__ = ["N_TP", "terrain_entries"]

#: length of the profile's parameter vector tp: grade, step heights, step
#: positions, step rate, Fourier amplitudes, wavenumbers, phases
N_TP = 1 + 2 * MAX_STEPS + 1 + 3 * N_FOURIER


def terrain_entries(terrain: Terrain | None) -> dict[str, object]:
    """The kernels' P entries of a terrain: "slope" (the line angle, rad),
    "profiled" (1 where the profile is not zero: the general torque
    transform) and "terrain" (tp, N_TP)."""
    terrain = terrain or Terrain()
    tp = np.zeros(N_TP)
    tp[0] = terrain.grade
    for i, (h, x) in enumerate(terrain.steps):
        tp[1 + i] = h
        tp[1 + MAX_STEPS + i] = x
    tp[1 + 2 * MAX_STEPS] = 1.0 / STEP_WIDTH
    f = np.asarray(terrain.fourier, float)
    o = 2 + 2 * MAX_STEPS
    tp[o:o + N_FOURIER], tp[o + N_FOURIER:o + 2 * N_FOURIER], tp[o + 2 * N_FOURIER:] = f[:, 0], f[:, 1], f[:, 2]
    return {"slope": terrain.line_angle, "profiled": float(terrain.profiled), "terrain": tp}
