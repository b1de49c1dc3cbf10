"""Floquet multipliers of a period-one gait: the eigenvalues of DP at z*.

`floquet(P, z*)` returns them sorted by modulus (largest first), with
eigenvectors named by reduced coordinate; the spectral radius is
`floquet_max` (< 1: the gait is locally asymptotically stable, and a small
perturbation decays by about that factor per application of P). The FD
step is checked by halving it: `step_change` is the largest change of a
multiplier (matched by sorting) between h and h/2.

`modes(fl, scale)` describes each eigenvector. The reduced coordinates mix
units (rad, rad/s) and sizes (a foot rate swings by ~15 rad/s over a
stride, the torso angle by ~0.05 rad), so a unit-norm eigenvector is
dominated by the largest rate whatever the mode. Each component is
therefore expressed in units of `scale`, the coordinate's range over one
stride of the gait (`stride_ranges`): "th 0.7" means a perturbation of 0.7
torso-angle ranges. A multiplier at or below `zero_multiplier` (1e-4, or 10
times the FD step's change when that is larger) is zero to the accuracy of
the FD Jacobian: the return map collapses that direction (the impact and
the constraints remove it), its eigenvector is numerically arbitrary, and
the mode is marked negligible.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walktune.stability.fixed_point import DEFAULT_FD_STEP, Linearization, jacobian

__all__ = ["Floquet", "floquet", "multipliers_of", "modes", "stride_ranges", "zero_multiplier", "STEP_CHANGE_TOL",
           "ZERO_MULTIPLIER"]

#: The FD step is accepted when no multiplier changes by more than this on halving.
STEP_CHANGE_TOL = 1e-3
#: A multiplier of modulus at or below this is zero to the FD Jacobian's accuracy (module docstring).
ZERO_MULTIPLIER = 1e-4


def multipliers_of(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(eigenvalues (n,), eigenvectors (n, n) as columns), sorted by modulus,
    largest first (ties: by real part, then imaginary part)."""
    w, V = np.linalg.eig(A)
    order = sorted(range(len(w)), key=lambda i: (-round(abs(w[i]), 12), -w[i].real, -w[i].imag))
    return w[order], V[:, order]


@dataclass(frozen=True)
class Floquet:
    """multipliers (n,) complex, largest modulus first; vectors (n, n)
    (column k belongs to multipliers[k], unit 2-norm); names: coordinate
    names (n,); floquet_max: spectral radius; h: FD step; step_change: max
    |mu(h) - mu(h/2)| (None when not checked); linearization: DP at h."""

    multipliers: np.ndarray
    vectors: np.ndarray
    names: tuple[str, ...]
    floquet_max: float
    h: float
    step_change: float | None
    linearization: Linearization


def _scaled(v, scale=None) -> np.ndarray:
    """v / scale, unit 2-norm, turned so that its largest component is real and positive."""
    v = np.asarray(v, complex) / (1.0 if scale is None else np.asarray(scale, float))
    v = v / np.linalg.norm(v)
    big = v[int(np.argmax(np.abs(v)))]
    return v * (abs(big) / big)


def zero_multiplier(step_change: float | None) -> float:
    """The modulus at or below which a multiplier counts as zero (module docstring)."""
    return max(ZERO_MULTIPLIER, 10.0 * step_change) if step_change is not None else ZERO_MULTIPLIER


def stride_ranges(z_path: np.ndarray) -> np.ndarray:
    """Per coordinate, max - min of the reduced coordinates along one stride,
    z_path (N, dim) (rad, rad/s); a coordinate that does not move gets 1."""
    z_path = np.asarray(z_path, float)
    r = z_path.max(axis=0) - z_path.min(axis=0)
    return np.where(r > 1e-9, r, 1.0)


def modes(fl: Floquet, scale=None, *, leading: int = 3) -> list[dict]:
    """One plain dict per multiplier (fl's order): multiplier [re, im],
    modulus, negligible (|mu| <= zero_multiplier), vector {name: [re, im]}
    (the eigenvector, unit 2-norm, in the coordinates' own units), scaled
    {name: [re, im]} (in units of scale (dim,), unit 2-norm, its largest
    component real and positive) and leading: the `leading` names of the
    largest scaled components, largest first (empty when negligible)."""
    tol = zero_multiplier(fl.step_change)
    out = []
    for k, mu in enumerate(fl.multipliers):
        raw = _scaled(fl.vectors[:, k])
        sc = _scaled(fl.vectors[:, k], scale)
        negligible = bool(abs(mu) <= tol)
        order = [] if negligible else [fl.names[i] for i in np.argsort(-np.abs(sc), kind="stable")[:leading]]
        out.append({
            "multiplier": [float(mu.real), float(mu.imag)], "modulus": float(abs(mu)), "negligible": negligible,
            "vector": {n: [float(c.real), float(c.imag)] for n, c in zip(fl.names, raw)},
            "scaled": {n: [float(c.real), float(c.imag)] for n, c in zip(fl.names, sc)},
            "leading": order,
        })
    return out


def floquet(P, z_star, *, h: float = DEFAULT_FD_STEP, check_step: bool = True,
            linearization: Linearization | None = None) -> Floquet:
    """Floquet multipliers of P at z_star (module docstring). Uses the given
    linearization at step h if any; check_step repeats the Jacobian at h/2."""
    lin = linearization if linearization is not None and linearization.h == h else jacobian(P, z_star, h=h)
    if not lin.ok:
        raise ValueError(f"Floquet multipliers: {lin.reason}")
    w, V = multipliers_of(lin.A)
    change = None
    if check_step:
        half = jacobian(P, z_star, h=h / 2, center=lin.center)
        if half.ok:
            w2, _ = multipliers_of(half.A)
            change = float(np.max(np.abs(w - w2)))
    names = tuple(getattr(P, "names", tuple(f"z{i}" for i in range(len(w)))))
    return Floquet(w, V, names, float(np.max(np.abs(w))), h, change, lin)
