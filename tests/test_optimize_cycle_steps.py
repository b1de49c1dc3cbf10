"""walktune.optimize.cycle_steps (`walktune optimize --form cycle --nodes 2`): the two nodes' constraint rows and
rho's product-rule gradient against central differences on tuned_efficient's `joints` gait and Table II's ideal
one, the two-node problem at the one-node form's limit cycle, a small optimisation the simulator verifies, bad
input."""
from __future__ import annotations

import numpy as np
import pytest

import walktune as wt
from walktune.cli import main
from walktune.cli.optimize import NODE_COUNTS as CLI_NODE_COUNTS
from walktune.config import load_initial_states, resolve_gains_path
from walktune.optimize.cycle import CycleProblem
from walktune.optimize.cycle_refine import refine_cycle
from walktune.optimize.cycle_steps import NODE_COUNTS, StepCycleProblem, cycle_problem
from walktune.optimize.selection import GainSelection
from walktune.stability import prepare
from walktune.stability.sensitivity.newton import find_fixed_point_exact

from _cycle_fd import check_columns

NAMES = ("k_d2@1", "th_l@1", "th_b")  # N m/rad, deg, deg


def _selection(gains):
    """NAMES around their values: gains x [0.5, 2], angles +- 8 and 6 degrees."""
    st = np.array([gains.get(n) for n in NAMES])
    return GainSelection(NAMES, st, np.array([st[0] * 0.5, st[1] - 8.0, st[2] - 6.0]),
                         np.array([st[0] * 2.0, st[1] + 8.0, st[2] + 6.0]), "test")


@pytest.fixture(scope="module", params=[("tuned_efficient", "joints"), ("table2", "ideal")], ids=lambda p: p[0])
def nodes(request, biped):
    """(one-node problem, its x at the exact fixed point, two-node problem, its x there: z_2 = G(z*)) of the gait
    from fig4."""
    name, actuation = request.param
    gains = wt.Gains.from_yaml(resolve_gains_path(name))
    P, z0 = prepare(biped, gains, wt.initial_state("fig4", biped), actuation=actuation,
                    touching=load_initial_states()["fig4"].contact)
    fp = find_fixed_point_exact(P, z0)
    assert fp.converged
    one = CycleProblem(P0=P, gains=gains, selection=_selection(gains))
    two = StepCycleProblem(P0=P, gains=gains, selection=_selection(gains))
    return one, one.x0(fp.z), two, two.x0(fp.z)


def test_two_node_rows_and_rho_gradient_against_central_differences(nodes):
    """Every row (cot, both closures, speed, rho) along every gain and one direction of each node's z: the exact
    rows (the steps' [B | A], -I, the stride's sums) and rho's product-rule gradient of the monodromy A_2 A_1
    against central differences of the two-node problem's own values."""
    _, _, prob, x = nodes
    pt = prob.evaluate(x)
    assert pt.ok, pt.reason
    assert pt.jacobian is not None and pt.jacobian.shape == (2 + 2 * prob.dim, prob.n + 2 * prob.dim)
    exact = np.vstack([pt.jacobian, prob.rho_jacobian(x)])
    n, dim = prob.n, prob.dim
    check_columns(prob, x, exact, [0, 1, 2, n + 3, n + dim + 1])


def _chart_drift(prob, x) -> float:
    """max |full(reduce(s)) - s| of the state s at node 1's left strike (mirrored): what the second node's chart
    removes of the drift of the held contacts' constraints over the step (the stride's single rollout keeps it)."""
    c = prob.step_map_at(x)(prob.stride_start(x))
    q, qd = prob.P0.coords.full(c.z)
    return float(max(np.abs(q[1:] - c.q[1:]).max(), np.abs(qd - c.qdot).max()))  # q[0]: the chart's reference x


def test_at_the_one_node_limit_cycle(nodes):
    """At the one-node form's exact fixed point z* (z_1 = z*, z_2 = G(z*)): the first closure is zero, the second
    is the one node's residual plus G(G(z*)) - P(z*), which is the held contacts' constraint drift over a step
    that the second node's chart takes out (its measured size bounds it); the monodromy's spectral radius, the
    stride's cot, speed and period are the one node's to within that drift. The two nodes' own limit cycle there
    (`on_cycle`, the problem's start) closes to 1e-10, that drift's order away, with the same rho."""
    one, x1, two, x2 = nodes
    u, z = one.split(x1)
    raw = np.r_[u, z, two.step_map_at(x1)(z).z]
    p1, p0, p2 = one.evaluate(x1), two.evaluate(raw), two.evaluate(x2)
    assert p1.ok and p0.ok and p2.ok, (p0.reason, p2.reason)
    dim = two.dim
    drift = _chart_drift(two, raw)
    assert 0 < drift < 1e-7
    assert np.abs(p0.closure[:dim]).max() == 0.0
    assert np.abs(p0.closure[dim:]).max() <= np.abs(p1.closure).max() + 5 * drift
    assert p0.rho == pytest.approx(p1.rho, abs=5 * drift)
    for key in ("cot", "speed", "period"):
        assert getattr(p0, key) == pytest.approx(getattr(p1, key), rel=5 * drift), key
    # the stride's events step by step: the first step's are the stride's first half; the second's, in the mirrored
    # frame, the same again (a symmetric gait)
    m = len(two.events[0])
    assert len(p0.events) == len(p1.events) and p0.events[:m] == p1.events[:m] == p0.events[m:]
    assert np.abs(p2.closure).max() <= 1e-10
    assert np.abs(x2 - raw).max() <= 100 * drift
    assert p2.rho == pytest.approx(p1.rho, abs=5 * drift)


def test_node_counts_and_the_cli_agree_and_bad_counts_are_refused(tmp_path, capsys):
    assert CLI_NODE_COUNTS == NODE_COUNTS == (1, 2)
    with pytest.raises(ValueError, match="nodes 3"):
        cycle_problem(nodes=3, P0=None, gains=None, selection=None)
    code = main(["optimize", "--actuation", "ideal", "--nodes", "2", "--out", str(tmp_path / "o.yaml")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "--nodes 2: only --form cycle has shooting nodes" in err, err
    assert not any(tmp_path.iterdir())


@pytest.mark.slow  # IPOPT on the two nodes and its 20 s verifications: 8 s here (load 5), more on a busy machine
def test_small_two_node_problem_lowers_cot_and_verifies(biped, table2):
    """Three gains of Table II's ideal gait from fig4 at 0.70 +- 0.03 m/s on two nodes: IPOPT lowers the stride's
    cot and the simulator verifies the result (its gait walks on the nodes' orbit)."""
    res = refine_cycle(biped=biped, gains=table2, selection=_selection(table2), actuation="ideal",
                       q0=wt.initial_state("fig4", biped), touching=load_initial_states()["fig4"].contact,
                       start_name="fig4", speed=0.70, speed_tol=0.03, bound=10.0, max_iter=10, tol=1e-5, nodes=2)
    assert res.sizes["nodes"] == 2 and res.sizes["variables"] == 3 + 12 and res.sizes["constraints"] == 14
    assert res.verified, res.verification.summary() if res.verification else res.status
    sim = res.verification.sim
    assert sim["cot_stride"] < res.start["cot_stride"] - 1e-3
    assert 0.70 - 0.035 <= sim["speed"] <= 0.70 + 0.035
    assert res.nlp_cot == pytest.approx(sim["cot_stride"], rel=0.02)


@pytest.mark.slow  # the small problem through the command line: 7 s here (load 5)
def test_cli_two_nodes_writes_a_verified_gain_file_that_says_so(table2, tmp_path, capsys):
    """`walktune optimize --form cycle --nodes 2` on the small problem: exit 0, the NLP's sizes printed with two
    nodes, and the written file's provenance names the form and the two nodes."""
    import yaml

    sel = _selection(table2)
    space = tmp_path / "space.yaml"
    space.write_text("space:\n" + "".join(f"  {n}: {{low: {float(lo)!r}, high: {float(hi)!r}}}\n"
                                          for n, lo, hi in zip(NAMES, sel.low, sel.high)))
    out = tmp_path / "two.yaml"
    code = main(["optimize", "--actuation", "ideal", "--form", "cycle", "--nodes", "2", "--space", str(space),
                 "--speed", "0.70", "--speed-tol", "0.03", "--floquet-bound", "10", "--max-iter", "10",
                 "--out", str(out)])
    got = capsys.readouterr()
    text = got.out
    assert code == 0, got.err
    assert "'nodes': 2" in text and "'variables': 15" in text
    prov = yaml.safe_load(out.read_text())["provenance"]
    assert prov["form"] == "cycle" and prov["nodes"] == 2
