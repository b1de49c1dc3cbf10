"""The plant variants: how the controller's torques reach the model.

A `PlantVariant` is one point of three axes: the actuation (`Actuation`:
Q_d of eq. (16) drives the model, or E u with u of eq. (15)), how sliding
constraints are held (`Sliding`: none, the Filippov blend, the KKT solve of
eq. (13) under zero force, or that solve with exactly one sliding
constraint), whether the controller's model of M and A is wrong (the
multipliers err_M, err_A of p), whether the ground has a height profile
(`ground`: the rows of eq. (3), gaps and fall guards follow p's "terrain",
and eq. (15) uses the general internal forces, `walktune.plant.terrain`;
the others keep the straight ground line's expressions exactly) and, in
`joints`, whether a robot's actuators act (`walktune.robot.actuation`: the
P entries u_max .. copper; the variants without them never read those
entries, so that the paper's world runs today's compiled arithmetic, fused
multiply-adds included) and whether the feet have Coulomb friction
(`friction`: a finite mu of p, slipping feet, `walktune.plant.friction`;
the others hold every held point without slip, an infinite mu). Its `name` is the kernel variant's name of
the compiled libraries and the generated C ('ideal', 'joints', 'qp1_err',
...): `VARIANTS` lists them all, `PlantVariant.of_name` reads one back.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum

__all__ = ["LINE_VARIANTS", "VARIANTS", "Actuation", "PlantVariant", "Sliding"]


class Actuation(StrEnum):
    """joints: Q_u = E u with u of eq. (15) (physically consistent); ideal:
    Q_d of eq. (16) drives the model directly."""

    JOINTS = "joints"
    IDEAL = "ideal"


class Sliding(StrEnum):
    """How constraints held with zero force are treated (`joints` only).

    none: no sliding constraint (or `ideal`); blend: the Filippov blend of
    the torques with and without each sliding constraint; qp: eq. (13)/(15)
    with zero force on the sliding constraints (a KKT solve) and one release
    test per sliding constraint; qp1: qp with exactly one sliding constraint
    (one release test, the same numbers)."""

    NONE = "none"
    BLEND = "blend"
    QP = "qp"
    QP1 = "qp1"


#: the base name of each (actuation, sliding) pair (the C names of today's kernels)
_BASE = {(Actuation.IDEAL, Sliding.NONE): "ideal", (Actuation.JOINTS, Sliding.NONE): "joints",
         (Actuation.JOINTS, Sliding.BLEND): "slide", (Actuation.JOINTS, Sliding.QP): "qp",
         (Actuation.JOINTS, Sliding.QP1): "qp1"}
_SUFFIX = "_err"
_GROUND = "_ground"
_ACT_SUFFIX = "_act"
_FRIC = "_fric"


@dataclass(frozen=True, kw_only=True)
class PlantVariant:
    """actuation: `Actuation`; sliding: `Sliding` (NONE in `ideal`);
    model_error: the controller's eq. (15) uses M and A times the multipliers
    err_M, err_A of p (else the plant's own M and A, their factorizations
    shared with eq. (7)); ground: the terrain's height profile of p
    (`walktune.plant.terrain`; else the ground line of p's slope);
    actuators: a robot's actuators (saturation, torque-speed limit, rotor
    inertia, joint friction, losses; `joints` only); sampled: the held
    torques u_hold of p drive the joints (a sampled controller's zero-order
    hold, `walktune.sim.sampled`; its library also holds the controller,
    eq. (15) at a sensed state: the variant 'held'; on the ground line only);
    friction: Coulomb friction of the feet with the P entries mu and slip
    (`walktune.plant.friction`: the plant's eq. (7) with slipping feet, the
    stick/slip guards; eq. (15) keeps its no-slip contact model)."""

    actuation: Actuation
    sliding: Sliding = Sliding.NONE
    model_error: bool = False
    ground: bool = False
    actuators: bool = False
    sampled: bool = False
    friction: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.actuation, Actuation):
            raise TypeError(f"PlantVariant: actuation must be an Actuation, got {self.actuation!r}")
        if not isinstance(self.sliding, Sliding):
            raise TypeError(f"PlantVariant: sliding must be a Sliding, got {self.sliding!r}")
        if not isinstance(self.model_error, bool):
            raise TypeError(f"PlantVariant: model_error must be a bool, got {self.model_error!r}")
        if not isinstance(self.ground, bool):
            raise TypeError(f"PlantVariant: ground must be a bool, got {self.ground!r}")
        if (self.actuation, self.sliding) not in _BASE:
            raise ValueError(f"PlantVariant: actuation {self.actuation.value} has no sliding {self.sliding.value}")
        if not isinstance(self.actuators, bool):
            raise TypeError(f"PlantVariant: actuators must be a bool, got {self.actuators!r}")
        if self.actuators and self.actuation is not Actuation.JOINTS:
            raise ValueError("PlantVariant: a robot's actuators act in joints only")
        if self.sampled and not (self.actuators and self.sliding is Sliding.NONE and not self.model_error
                                 and not self.ground):
            raise ValueError("PlantVariant: a sampled controller needs joints with actuators, no sliding, no model"
                             " error, on the ground line")
        if not isinstance(self.friction, bool):
            raise TypeError(f"PlantVariant: friction must be a bool, got {self.friction!r}")
        if self.friction and self.sampled:
            raise ValueError("PlantVariant: a sampled controller with Coulomb friction is not built")

    @property
    def base(self) -> str:
        """The name without the actuator and model-error suffixes ('ideal', 'joints', 'slide', 'qp', 'qp1')."""
        return _BASE[(self.actuation, self.sliding)]

    @property
    def name(self) -> str:
        """The kernel variant's name ('ideal', 'ideal_err', 'joints', 'slide', 'qp', 'qp1', 'joints_err', ...,
        'joints_act', 'qp1_act_err', 'joints_ground', 'joints_act_err_ground', ..., 'joints_fric',
        'ideal_ground_fric', ...; 'held')."""
        if self.sampled:
            return "held"
        return (self.base + (_ACT_SUFFIX if self.actuators else "") + (_SUFFIX if self.model_error else "")
                + (_GROUND if self.ground else "") + (_FRIC if self.friction else ""))

    @classmethod
    def of_name(cls, name: str) -> PlantVariant:
        """The variant called `name` (one of `VARIANTS`); ValueError otherwise."""
        try:
            return _BY_NAME[name]
        except (KeyError, TypeError):
            raise ValueError(f"kernel variant {name!r}: expected one of {', '.join(VARIANTS)}") from None

    def __str__(self) -> str:
        return self.name


_PAIRS = ((False, [(Actuation.IDEAL, Sliding.NONE)]), (True, [(Actuation.IDEAL, Sliding.NONE)]),
          (False, [(Actuation.JOINTS, s) for s in (Sliding.NONE, Sliding.BLEND, Sliding.QP, Sliding.QP1)]),
          (True, [(Actuation.JOINTS, s) for s in (Sliding.NONE, Sliding.BLEND, Sliding.QP, Sliding.QP1)]))
_ALL = [PlantVariant(actuation=a, sliding=s, model_error=e, ground=g, actuators=r)
        for g in (False, True) for r in (False, True)
        for e, pairs in _PAIRS for a, s in pairs if not (r and a is Actuation.IDEAL)]
_ALL.append(PlantVariant(actuation=Actuation.JOINTS, actuators=True, sampled=True))
_ALL += [replace(v, friction=True) for v in _ALL if not v.sampled]
_BY_NAME = {v.name: v for v in _ALL}
#: every variant's name, in the order of the kernel cache (`walktune.codegen`)
VARIANTS = tuple(_BY_NAME)
#: the variants on a straight ground line without a robot's actuators (today's)
LINE_VARIANTS = VARIANTS[:10]
assert LINE_VARIANTS == ("ideal", "ideal_err", "joints", "slide", "qp", "qp1", "joints_err", "slide_err", "qp_err",
                         "qp1_err")
