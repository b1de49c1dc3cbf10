"""Shared helpers of the lane tests: C sources compiled into one shared library and called through ctypes
(`link`, `run`), and the phases of a traced `joints` stride of tuned_efficient from fig4 (`joints_phases`)."""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from walktune.stability.sensitivity.compiled import _compile


def link(sources: list[str], folder: Path, tag: str):
    """The C sources compiled as the lane libraries are (`compiled._compile`: each unit on its own at CFLAGS, at
    once, then linked) into `tag`.so in `folder`; its function `call(const double **arg, double **res)`."""
    lib = ctypes.CDLL(str(_compile(sources, tag, folder)))
    lib.call.argtypes = [ctypes.POINTER(ctypes.c_void_p)] * 2
    return lib.call


def run(call, args: list[np.ndarray], outs: list[np.ndarray]) -> None:
    """call(arg, res) on the buffers of the contiguous float arrays args and outs (outs written in place)."""
    a = (ctypes.c_void_p * len(args))(*[x.ctypes.data for x in args])
    r = (ctypes.c_void_p * len(outs))(*[x.ctypes.data for x in outs])
    call(a, r)


def joints_phases():
    """(biped, phases): `walktune.stability.sensitivity.stride._phases` of tuned_efficient's traced `joints`
    stride from fig4's fixed-point guess (`walktune.stability.prepare`)."""
    import walktune as wt
    from walktune.config import load_initial_states
    from walktune.stability import prepare
    from walktune.stability.sensitivity import stride

    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    P, z0 = prepare(biped, gains, wt.initial_state("fig4", biped), actuation="joints",
                    touching=load_initial_states()["fig4"].contact)
    assert P is not None
    res, trace, i_hit = stride._rollout(P, np.asarray(z0, float), None)
    return biped, list(stride._phases(res, trace, i_hit))
