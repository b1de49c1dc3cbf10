"""The ground under the feet: a height profile y = h(x) (`Terrain`, `parse_terrain`).

Families (the spec strings of `--terrain` and of study files' `terrain:`):

- ``flat``: y = 0 (the default; the kernels' outputs are today's).
- ``slope:DEG``: the straight line through the origin at DEG degrees,
  positive uphill along +x (`--slope DEG` is a shorthand for it). It is
  carried exactly as the kernels' line angle (P entry "slope").
- ``ramp:DEG``: the same straight slope, but carried as a height profile
  h(x) = tan(DEG) x on level ground (normals and tangents from h', the
  profile's torque transform): a check of the profile path against the
  line, not a different ground.
- ``steps:H1@X1,H2@X2,...``: level ground with a step of height Hk (m,
  positive up) at xk (m); each vertical edge is a steep smooth ramp
  Hk (1 + tanh((x - Xk) / w)) / 2 of half-width w = `STEP_WIDTH` (5 mm: the
  ramp rises from 12 % to 88 % of Hk within 2 w; a 5 cm step is 79 degrees
  steep at its middle), so the normal stays continuous and a toe meeting the
  edge gets an ordinary, very steep contact (no corner contact).
- ``rough:sigma=S,corr=L,seed=N``: a seeded random Fourier series with a
  Gaussian spectrum, h(x) = S sqrt(2 / NF) sum_j cos(k_j x + phi_j) with
  k_j ~ Normal(0, 1 / L^2) and phi_j ~ Uniform(0, 2 pi), NF = `N_FOURIER`
  terms (the random-feature form of a stationary Gaussian process with
  covariance S^2 exp(-r^2 / (2 L^2))): RMS height S (m), correlation length
  L (m), smooth (every derivative continuous, so the normals and curvature
  that eq. (3) and its Adot qdot need are exact), cheap and exact in CasADi
  (a sum of cosines, no table or spline), and the same seed gives the same
  profile on every machine (numpy's PCG64). Limitation: only the toe and
  heel touch the ground; the sole between them may cut a bump shorter than
  the foot (about 0.27 m), as the paper's two-point foot does.

`Terrain.height(x)`, `.slope(x)` (dh/dx) and `.curvature(x)` (d2h/dx2) are
vectorised numpy; `walktune.plant.terrain` is the same formula for the
kernels (CasADi) and the parameter vector they read.
"""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

__all__ = ["KINDS", "MAX_STEPS", "N_FOURIER", "PROFILED_KINDS", "STEP_WIDTH", "Terrain", "parse_terrain"]

#: the families of `parse_terrain`
KINDS = ("flat", "slope", "ramp", "steps", "rough")
#: the families carried as a height profile (the kernels' ground variants), not as the ground line
PROFILED_KINDS = ("ramp", "steps", "rough")
#: at most this many steps in a `steps` terrain (the kernels' P entry "steps")
MAX_STEPS = 8
#: terms of the `rough` family's Fourier series (the kernels' P entry "fourier")
N_FOURIER = 16
#: m: half-width of the smooth ramp that stands for a step's vertical edge
STEP_WIDTH = 0.005
_SYNTAX = ("flat | slope:DEG | ramp:DEG | steps:H1@X1,H2@X2,... (m) | "
           "rough:sigma=S,corr=L,seed=N (S, L in m)")


@dataclass(frozen=True)
class Terrain:
    """A ground profile y = h(x) (module docstring).

    kind: one of KINDS; slope_deg: the line's angle (slope, ramp), degrees,
    positive uphill; steps: ((height m, x m), ...) of a `steps` terrain;
    sigma: RMS height, m, and corr: correlation length, m, and seed of a
    `rough` terrain. The Fourier terms of `rough` are drawn from the seed
    once (`fourier`: (N_FOURIER, 3) amplitude m, wavenumber 1/m, phase rad).
    """

    kind: str = "flat"
    slope_deg: float = 0.0
    steps: tuple[tuple[float, float], ...] = ()
    sigma: float = 0.0
    corr: float = 0.0
    seed: int = 0
    fourier: np.ndarray = field(default_factory=lambda: np.zeros((N_FOURIER, 3)), repr=False, compare=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind {self.kind!r}: expected one of {', '.join(KINDS)}")
        if not (math.isfinite(self.slope_deg) and abs(self.slope_deg) < 45.0):
            raise ValueError(f"angle {self.slope_deg!r} deg: expected a number between -45 and 45")
        if len(self.steps) > MAX_STEPS:
            raise ValueError(f"at most {MAX_STEPS} steps, got {len(self.steps)}")
        for h, x in self.steps:
            if not (math.isfinite(h) and math.isfinite(x) and abs(h) <= 0.5):
                raise ValueError(f"step {h:g}@{x:g}: expected a finite height within 0.5 m and a finite x")
        if self.kind == "rough":
            if not (math.isfinite(self.sigma) and self.sigma >= 0):
                raise ValueError(f"sigma = {self.sigma!r}: expected a number >= 0 (m)")
            if not (math.isfinite(self.corr) and self.corr > 0):
                raise ValueError(f"corr = {self.corr!r}: expected a number > 0 (m)")
        table = np.zeros((N_FOURIER, 3))
        if self.kind == "rough":
            rng = np.random.default_rng(int(self.seed))
            table[:, 1] = rng.normal(0.0, 1.0 / self.corr, N_FOURIER)
            table[:, 2] = rng.uniform(0.0, 2 * math.pi, N_FOURIER)
            table[:, 0] = self.sigma * math.sqrt(2.0 / N_FOURIER)
        table.setflags(write=False)
        object.__setattr__(self, "fourier", table)

    # what the kernels see ----------------------------------------------------
    @property
    def line_angle(self) -> float:
        """rad: the angle of the kernels' ground line (P "slope"): a `slope`'s, else 0."""
        return math.radians(self.slope_deg) if self.kind == "slope" else 0.0

    @property
    def grade(self) -> float:
        """1: the linear term of the height profile (a `ramp`'s tan(angle), else 0)."""
        return math.tan(math.radians(self.slope_deg)) if self.kind == "ramp" else 0.0

    @property
    def profiled(self) -> bool:
        """True when the ground is not one straight line carried as the kernels' line angle."""
        return self.kind in PROFILED_KINDS

    @property
    def spec(self) -> str:
        """The spec string that `parse_terrain` reads back to this terrain."""
        if self.kind == "flat":
            return "flat"
        if self.kind in ("slope", "ramp"):
            return f"{self.kind}:{self.slope_deg:g}"
        if self.kind == "steps":
            return "steps:" + ",".join(f"{h:g}@{x:g}" for h, x in self.steps)
        return f"rough:sigma={self.sigma:g},corr={self.corr:g},seed={self.seed}"

    # the profile, vectorised numpy --------------------------------------------
    def _profile(self, x, order: int):
        """d^order h / dx^order of the profile part (ramp, steps, rough) at x."""
        x = np.asarray(x, float)
        out = np.zeros_like(x)
        if order == 0:
            out = out + self.grade * x
        elif order == 1:
            out = out + self.grade
        rate = 1.0 / STEP_WIDTH
        for h, x0 in self.steps:
            th = np.tanh((x - x0) * rate)
            if order == 0:
                out = out + 0.5 * h * (1 + th)
            elif order == 1:
                out = out + 0.5 * h * rate * (1 - th ** 2)
            else:
                out = out - h * rate ** 2 * th * (1 - th ** 2)
        for a, k, ph in self.fourier:
            arg = k * x + ph
            out = out + a * (np.cos(arg), -k * np.sin(arg), -k * k * np.cos(arg))[order]
        return out

    def height(self, x: npt.ArrayLike) -> np.ndarray:
        """h(x), m (x in m; numpy, vectorised)."""
        if self.kind == "slope":
            return np.tan(self.line_angle) * np.asarray(x, float)
        return self._profile(x, 0)

    def slope(self, x):
        """dh/dx at x (1)."""
        if self.kind == "slope":
            return np.full_like(np.asarray(x, float), math.tan(self.line_angle))
        return self._profile(x, 1)

    def curvature(self, x):
        """d2h/dx2 at x (1/m)."""
        if self.kind == "slope":
            return np.zeros_like(np.asarray(x, float))
        return self._profile(x, 2)

    def gap(self, px: npt.ArrayLike, py: npt.ArrayLike) -> np.ndarray:
        """Height of points (px, py) above the ground along its normal to
        first order, (py - h(px)) / sqrt(1 + h'(px)^2), m: exactly the
        normal distance on a straight line, zero exactly on the ground
        (the kernels' gap of the contact guards)."""
        px, py = np.asarray(px, float), np.asarray(py, float)
        return (py - self.height(px)) / np.sqrt(1.0 + self.slope(px) ** 2)


def _number(text: str, what: str, spec: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"terrain {spec!r}: {what} = {text!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"terrain {spec!r}: {what} = {text!r} is not finite")
    return v


def parse_terrain(spec: str) -> Terrain:
    """A `Terrain` from its spec (module docstring); a one-line ValueError
    naming the spec and what is wrong otherwise."""
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"terrain {spec!r}: expected {_SYNTAX}")
    text = spec.strip()
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in KINDS:
        close = difflib.get_close_matches(kind, KINDS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"terrain {spec!r}: unknown kind {kind!r}{hint}; expected {_SYNTAX}")
    try:
        if kind == "flat":
            if rest.strip():
                raise ValueError(f"terrain {spec!r}: 'flat' takes no parameters")
            return Terrain()
        if kind in ("slope", "ramp"):
            if not rest.strip():
                raise ValueError(f"terrain {spec!r}: expected {kind}:DEG")
            return Terrain(kind=kind, slope_deg=_number(rest.strip().removesuffix("deg"), "the angle", spec))
        if kind == "steps":
            steps = []
            for item in filter(None, (s.strip() for s in rest.split(","))):
                m = re.fullmatch(r"([^@]+)@([^@]+)", item)
                if not m:
                    raise ValueError(f"terrain {spec!r}: step {item!r}: expected HEIGHT@X (m)")
                steps.append((_number(m[1], "a step height", spec), _number(m[2], "a step position", spec)))
            if not steps:
                raise ValueError(f"terrain {spec!r}: expected steps:H1@X1,H2@X2,... (m)")
            return Terrain(kind="steps", steps=tuple(steps))
        fields_: dict[str, str] = {}
        for item in filter(None, (s.strip() for s in rest.split(","))):
            key, eq, val = item.partition("=")
            key = key.strip()
            if not eq or key not in ("sigma", "corr", "seed"):
                raise ValueError(f"terrain {spec!r}: {item!r}: expected sigma=S, corr=L or seed=N")
            if key in fields_:
                raise ValueError(f"terrain {spec!r}: {key} given twice ({key}={fields_[key]} and {item!r})")
            fields_[key] = val.strip()
        missing = [k for k in ("sigma", "corr", "seed") if k not in fields_]
        if missing:
            raise ValueError(f"terrain {spec!r}: missing {', '.join(missing)} (rough:sigma=S,corr=L,seed=N)")
        seed = fields_["seed"]
        if not re.fullmatch(r"\d+", seed):
            raise ValueError(f"terrain {spec!r}: seed = {seed!r}: expected a whole number >= 0")
        return Terrain(kind="rough", sigma=_number(fields_["sigma"], "sigma", spec),
                       corr=_number(fields_["corr"], "corr", spec), seed=int(seed))
    except ValueError as exc:
        msg = str(exc)
        raise ValueError(msg if msg.startswith("terrain '") else f"terrain {spec!r}: {msg}") from None
