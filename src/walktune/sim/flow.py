"""The flow of the hybrid simulator: the compiled plant in the current mode.

eq. (7) with the mode's rows of eq. (3); Q_d of eq. (16) in `ideal`, E u with
u of eq. (15) in `joints` (the expressions: `walktune.plant`; their compiled
libraries: `walktune.sim.kernels`). A `Flow` owns the kernels' parameter
vector p (`walktune.plant.layout.P`), fills it for a mode (`Mode.flags`) and
picks the mode's `PlantVariant`; every kernel call goes through it.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from walktune.ground.terrain import Terrain
from walktune.plant.terrain_params import terrain_entries
from walktune.plant.gains import gain_table
from walktune.plant.layout import AUX as AUX_LAYOUT
from walktune.plant.layout import P
from walktune.plant.mode import FLAGS as _FLAGS
from walktune.plant.mode import Mode
from walktune.plant.variant import Actuation, PlantVariant, Sliding
from walktune.sim.adaptive import Driver
from walktune.sim.kernels import Kernel, Kernels

__all__ = ["Flow", "TrialEvaluations", "kept_anchors"]

_ANCHORS = P.slice("anchors")
_SLIP = P.slice("slip")
_TANGENTIAL = AUX_LAYOUT.slice("tangential")
#: per bit mask of the foot points that keep their no-slip anchors: the p indices of the others' anchors,
#: and the aux indices of their "tangential" positions (the new anchors)
_NEW_ANCHORS = tuple((np.array([_ANCHORS.start + i for i in range(4) if not both >> i & 1], dtype=np.intp),
                      np.array([_TANGENTIAL.start + i for i in range(4) if not both >> i & 1], dtype=np.intp))
                     for both in range(16))


def kept_anchors(mode: Mode, act: int, slip: Any) -> int:
    """The foot points (bits 0-3 of the contact set) whose no-slip anchors p keeps when the mode `mode` is
    written over the current one (contact set act, slip per foot): held by both, on a foot that slips in
    neither (`Flow.fill`, `TrialEvaluations`)."""
    both = mode.act & act
    if mode.slip[0] or slip[0]:
        both &= ~0b0011
    if mode.slip[1] or slip[1]:
        both &= ~0b1100
    return both & 0b1111

class Flow:
    """The compiled flow of one rollout.

    biped: `walktune.Biped`; gains: anything with `vector(state_r, state_l)`;
    actuation: 'ideal' or 'joints'; slope: rad (the ground line's angle);
    terrain: `walktune.ground.Terrain` or None (flat along that line; its
    profile goes to p, `walktune.plant.terrain`); baumgarte: 1/s; h_min: m;
    blend_states: bool; err: the controller model's entries of P
    (`ControllerModel.entries()`) or None (exact: ideal variant);
    sliding: `Sliding.QP` or `Sliding.BLEND`; actuators: the robot's actuator entries of P
    (`RobotProfile.kernel_entries()`) or None (the paper's: today's variants);
    sampled: a sampled controller drives the joints (the 'held' variant, its
    torques u_hold of p written by the compiled driver, `walktune.sim.sampled`);
    friction: the feet's Coulomb coefficient mu (math.inf: no slip, today's
    variants; finite: the friction variants, `walktune.plant.friction`).
    """

    def __init__(self, biped: Any, gains: Any, *, actuation: Actuation | str, slope: float, baumgarte: float,
                 h_min: float, blend_states: bool, err: dict[str, Any] | None, sliding: Sliding,
                 terrain: Terrain | None = None, actuators: dict[str, Any] | None = None, sampled: bool = False,
                 friction: float = math.inf):
        self.biped = biped
        self.friction = float(friction)
        self._fric = math.isfinite(self.friction)  # the friction variants
        self.actuation = Actuation(actuation)
        self.slope = slope
        self._sliding = Sliding(sliding)
        if self._sliding not in (Sliding.QP, Sliding.BLEND):
            raise ValueError(f"Flow: sliding {self._sliding.value!r}: expected qp or blend")
        self._err = err is not None  # the wrong-model variants
        # a ground with a height profile: the ground variants (`PlantVariant.ground`)
        self._ground = terrain is not None and terrain.profiled
        self._act = actuators is not None and self.actuation is Actuation.JOINTS  # a robot's actuators
        self.sampled = sampled and self.actuation is Actuation.JOINTS
        self._variants: dict[int, PlantVariant] = {}  # variant_of's, per sliding set
        self._ks = Kernels.for_biped(biped)
        # the variants a rollout may use, compiled in parallel on a new machine
        # (the plain one, one and two or more sliding constraints)
        self._ks.ensure(tuple(dict.fromkeys(self.variant_of(k).name for k in (0, 1, 3))))
        self._k: dict[tuple[str, PlantVariant], Kernel] = {}
        # p: the layout's defaults (`walktune.plant.layout.P`: the paper's
        # world) with what this rollout sets over them; the model error and
        # the robot's actuators (read by the _err / _act variants only) keep
        # their defaults (exact, the paper's) unless given, mu is read by the
        # friction variants only, and the kernel reads each leg's state of
        # the whole gain table from the flags
        self.p = P.build({**terrain_entries(terrain), "slope": slope, "baumgarte": baumgarte, "h_min": h_min,
                          "blend_states": float(blend_states), **(err or {}), "mu": self.friction,
                          **(actuators or {}), "gains": gain_table(gains)})
        self.act = 0  # held set of the mode p is filled for
        self.slip = (0, 0)  # the feet's slip signs of that mode
        self.variant = self.variant_of(0)
        self.calls = 0
        #: counts what writes the eval kernels' buffers or p (`TrialEvaluations` refills its buffers after it)
        self.stamp = 0
        self._geo_x: bytes | None = None
        self._geo = np.zeros(AUX_LAYOUT.size)
        self._finds: dict[PlantVariant, list[np.ndarray]] = {}
        self._drivers: dict[tuple[PlantVariant, bytes, bool], Driver] = {}
        self._entries: dict[Mode, tuple[np.ndarray, np.ndarray | None]] = {}
        self._evals: dict[int, Kernel] = {}  # the "eval" kernel per sliding set (`evaluate`)
        self._current: dict[bool, Driver] = {}  # `driver`'s of the mode p is filled for (by fixed)

    def _kernel(self, kind: str, variant: PlantVariant) -> Kernel:
        key = (kind, variant)
        if key not in self._k:
            self._k[key] = self._ks.kernel(kind, variant.name)
        kernel: Kernel = self._k[key]
        return kernel

    def _run(self, kind: str, variant: PlantVariant, x: np.ndarray, p: np.ndarray, h: float | None = None) -> Kernel:
        """Call kernel `kind` of `variant` on state x, parameters p (and step h s)."""
        k = self._kernel(kind, variant)
        self.stamp += 1
        k.args[0][:] = x
        k.args[1][:] = p
        if h is not None:
            k.args[2][0] = h
        k.run()
        self.calls += 1
        return k

    def variant_of(self, slide: int) -> PlantVariant:
        """The plant variant of a mode with the sliding set `slide` (bit mask; cached per slide: the mode
        selection asks for it at every trial mode, and it depends on the flow's fixed settings only)."""
        variant = self._variants.get(slide)
        if variant is None:
            variant = self._variants[slide] = self._variant_of(slide)
        return variant

    def _variant_of(self, slide: int) -> PlantVariant:
        if self.sampled:  # held torques: the plant holds no constraint by sliding
            return PlantVariant(actuation=Actuation.JOINTS, actuators=True, sampled=True)
        if self.actuation is Actuation.IDEAL or not slide:
            sliding = Sliding.NONE
        elif self._sliding is Sliding.QP and slide & (slide - 1) == 0:
            sliding = Sliding.QP1  # one sliding constraint: the same numbers, one release test
        else:
            sliding = self._sliding
        return PlantVariant(actuation=self.actuation, sliding=sliding, model_error=self._err, ground=self._ground,
                            actuators=self._act, friction=self._fric)

    # parameters ----------------------------------------------------------
    def geometry(self, x: np.ndarray) -> np.ndarray:
        """aux (NAUX,) at x in the current mode (a copy; cached for the last
        x): its "gap", "gap_rate", "tangential" and "ahead" entries do not
        depend on the mode."""
        key = np.asarray(x, float).tobytes()
        if key != self._geo_x:
            self._geo = self.evaluate_current(x)[1].copy()
            self._geo_x = key
        return self._geo

    def fill(self, p: np.ndarray, mode: Mode, x: np.ndarray) -> None:
        """Write a mode's flags (and slip signs) into p; no-slip anchors at x
        for the points that mode holds and the current mode does not, or
        whose foot slips in either (the others keep theirs)."""
        both = kept_anchors(mode, self.act, self.slip)
        if both != 0b1111:
            dst, src = _NEW_ANCHORS[both]
            p[dst] = self.geometry(x)[src]
        flags, signs = self._mode_entries(mode)
        p[_FLAGS] = flags
        if signs is not None:
            p[_SLIP] = signs

    def _mode_entries(self, mode: Mode) -> tuple[np.ndarray, np.ndarray | None]:
        """(flags (N_FLAGS,), the slip signs (2,) or None without friction) of a mode, cached per mode
        (`Mode.flags`, `Mode.slip_signs`: the mode selection writes them at every trial mode)."""
        got = self._entries.get(mode)
        if got is None:
            got = self._entries[mode] = (mode.flags(), mode.slip_signs() if self._fric else None)
        return got

    def set_mode(self, mode: Mode, x: np.ndarray) -> None:
        self.stamp += 1
        self.fill(self.p, mode, x)
        self.act = mode.act
        self.slip = mode.slip
        self.variant = self.variant_of(mode.slide)
        self._current.clear()

    def set_push(self, fx: float, fy: float) -> None:
        self.stamp += 1
        P.put(self.p, "fx", fx)
        P.put(self.p, "fy", fy)

    # kernel calls ----------------------------------------------------------
    def driver(self, *, fixed: bool = False) -> Driver:
        """The compiled driver of the current mode (`walktune.sim.adaptive`):
        its specialized kernels (`Kernels.special_driver`) or the variant's;
        the same for every rollout of this process until `Kernels.refresh_all`.
        fixed: fixed RK4 steps, which only the variant's generic library holds."""
        d = self._current.get(fixed)
        if d is None:
            d = self._current[fixed] = self._driver(fixed)
        return d

    def _driver(self, fixed: bool) -> Driver:
        flags = self.p[_FLAGS]
        slip = self.p[_SLIP] if self._fric else None  # a friction variant's mode: its feet's slip signs too
        key = (self.variant, flags.tobytes() + (b"" if slip is None else slip.tobytes()), fixed)
        d = self._drivers.get(key)
        if d is None:  # the mode's specialized kernels if this process has them, else the variant's
            name = self.variant.name
            # (the sampled controller's 'held' libraries specialize the plant's flow between the samples, their
            # controller kernel switches to the sensed sets it mostly sees: `walktune.codegen.functions`; a
            # friction variant's mode library also carries the mode's slip signs)
            special = None if fixed else self._ks.special_driver(
                name, flags.copy(), None if slip is None else slip.copy())
            if special is not None and self.sampled and special.sampled_fn is None:
                special = None  # (a 'held' library built without its sampled controller: not one to run)
            d = special or self._ks.driver(name)
            self._drivers[key] = d
        return d

    def request_special(self) -> None:
        """Have the specialized kernels of the modes this flow lacked compiled in the background."""
        self._ks.request_special()

    def evaluate(self, x: np.ndarray, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        """(guards (NG,), aux (NAUX,)) at state x in a trial mode (copies)."""
        k = self._evals.get(mode.slide)
        if k is None:
            k = self._evals[mode.slide] = self._kernel("eval", self.variant_of(mode.slide))
        # the trial mode's p is filled in the kernel's own argument buffer (its geometry, if fill needs it,
        # is evaluated before fill writes there)
        p = k.args[1]
        p[:] = self.p
        self.fill(p, mode, x)
        self.stamp += 1
        k.args[0][:] = x
        k.run()
        self.calls += 1
        return k.res[1].copy(), k.res[2].copy()

    def trials(self, x: np.ndarray) -> TrialEvaluations:
        """`evaluate` for the trial modes of one mode selection at state x (18,), in the mode p is filled
        for now (`TrialEvaluations`: the same numbers, what every trial mode shares written once)."""
        return TrialEvaluations(self, x)

    def evaluate_current(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(guards, aux) at x in the current mode (views of the kernel's buffers)."""
        k = self._run("eval", self.variant, x, self.p)
        return k.res[1], k.res[2]

    def probe(self, x: np.ndarray, h: float) -> list[np.ndarray]:
        """One RK4 step of h s: [state after (18,), guards (NG,) and aux at
        that state] (views of the kernel's buffers): what the driver's fixed
        steps locate events on (tests compare it with `walktune.sim.guards.locate`)."""
        k = self._run("probe", self.variant, x, self.p, h)
        return k.res

    def model(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M (9, 9) and A (10, 9, ROWS order) at x (copies): eq. (5)'s terms."""
        k = self._run("model", self.variant, x, self.p)
        finds = self._finds.get(self.variant)
        if finds is None:  # column-major nonzeros of M and A
            finds = self._finds[self.variant] = [np.asarray(k.fn.sparsity_out(i).find()) for i in (0, 1)]
        out = []
        for i, shape in ((0, (9, 9)), (1, (10, 9))):
            dense = np.zeros(shape[0] * shape[1])
            dense[finds[i]] = k.res[i]
            out.append(dense.reshape(shape[1], shape[0]).T)
        return out[0], out[1]


class TrialEvaluations:
    """`Flow.evaluate` at one state x (18,) for the trial modes of one mode selection, while the flow's mode
    (its p) stays as it is: what all trial modes share is written into each eval kernel's buffers once, not
    at every trial mode. A trial mode's p is the flow's p with its own flags and slip signs and, for the foot
    points it holds that the current mode does not (or whose foot slips in either), no-slip anchors at x
    (`Flow.fill`): the flags and slip signs are written per trial mode; p and the anchors only where the
    kernel's buffer holds another set of new anchors, and x only once per kernel. The same p and x as
    `Flow.evaluate` writes, so the same numbers (after any other evaluation of the flow's kernels or a change
    of its mode in between, everything is written again: `Flow.stamp`); called at another state, it is
    `Flow.evaluate`."""

    __slots__ = ("_filled", "_flow", "_geo", "_stamp", "x")

    def __init__(self, flow: Flow, x: np.ndarray):
        self._flow = flow
        self.x = x
        # x's geometry (its anchors), evaluated now, before the trial modes write the kernels' buffers (an
        # array `Flow.geometry` never writes again: it makes a new one for another x)
        self._geo = flow.geometry(x)
        #: per eval kernel (by id): the anchor pattern its p buffer holds since this selection wrote it, valid
        #: while the flow's stamp is _stamp (nothing else wrote the buffers or p since)
        self._filled: dict[int, int] = {}
        self._stamp = flow.stamp

    def __call__(self, x: np.ndarray, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        """(guards (NG,), aux (NAUX,)) at x in trial mode `mode` (copies), as `Flow.evaluate`."""
        flow = self._flow
        if x is not self.x:
            return flow.evaluate(x, mode)
        if flow.stamp != self._stamp:  # (another evaluation, or a new mode, since: write everything again)
            self._filled.clear()
            self._stamp = flow.stamp
        k = flow._evals.get(mode.slide)
        if k is None:
            k = flow._evals[mode.slide] = flow._kernel("eval", flow.variant_of(mode.slide))
        both = kept_anchors(mode, flow.act, flow.slip)  # the points whose no-slip anchors p keeps
        p = k.args[1]
        key = id(k)
        held = self._filled.get(key)
        if held != both:
            if held is None:
                k.args[0][:] = x
            p[:] = flow.p
            if both != 0b1111:
                dst, src = _NEW_ANCHORS[both]
                p[dst] = self._geo[src]
            self._filled[key] = both
        flags, signs = flow._mode_entries(mode)
        p[_FLAGS] = flags
        if signs is not None:
            p[_SLIP] = signs
        k.run()
        flow.calls += 1
        return k.res[1].copy(), k.res[2].copy()
