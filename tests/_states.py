"""Shared helpers of the physics tests: exactly consistent states."""
import numpy as np

from walktune.sim.initial import project_to_contacts

FIG5 = np.array([0, 1.24, 1.5, 1.86, 1.86, 0, 1.23, 1.23, 0.0])
FIG4 = np.array([0, 1.27, 1.57, 1.82, 1.78, 0.2, 1.31, 1.04, -0.35])

#: constraint sets of every kind: free flight, one point, a flat foot (two
#: identical no-slip rows), double support (overactuated), locked knees beside
#: flat feet (rank-deficient eq. (15)).
SETS = [
    (), ("heel_r",), ("toe_l",), ("toe_r", "heel_r"), ("toe_r", "heel_r", "knee_r"),
    ("heel_r", "toe_l"), ("toe_r", "heel_r", "toe_l"), ("toe_r", "heel_r", "toe_l", "heel_l"),
    ("toe_r", "heel_r", "toe_l", "heel_l", "knee_r", "knee_l"), ("toe_l", "knee_l"), ("knee_r",),
]


def consistent_state(biped, names, seed=0, slope=0.0, base=FIG5):
    """A configuration with the named constraints exactly on their surfaces
    and a random velocity that satisfies them (A qd = 0)."""
    rng = np.random.default_rng(seed)
    q = project_to_contacts(biped, base + rng.normal(0, 0.02, 9) * np.r_[0, 0, np.ones(7)], names, slope)
    qd = rng.normal(0, 0.5, 9)
    from walktune.contact.constraints import active_rows

    uni, slip = active_rows(names)
    if uni + slip:
        A, _ = biped.constraint_rows(q, qd, slope)
        Aa = A[uni + slip]
        qd = qd - np.linalg.pinv(Aa) @ (Aa @ qd)
    return q, qd
