"""Each experiment owns its paper claim (PAPER, as data) and its verdict()."""
from __future__ import annotations

import math

from walktune.experiments import pushes, slopes, speed_range, speeds, table3, uncertainty
from walktune.stability.criteria import Recovery
from walktune.experiments.gaits import GAITS
from walktune.batch.runner import ModelDraw, RolloutSummary
from walktune.experiments.speeds import GaitRun, GaitsResult


def summary(status="walking", speed=0.8, cot=None):
    return RolloutSummary("x", status, "", 10.0, {"speed": speed, **({"cot_positive": cot} if cot else {})})


def test_the_claims_are_the_papers_numbers():
    """Section IV-B of Braun & Goldfarb (2009), as the experiment modules hold it."""
    assert speeds.PAPER == {"order": ("slow", "normal", "fast"), "speed": {"slow": 0.68, "normal": 0.81, "fast": 0.92}}
    assert speeds.paper_order() == "0.68 < 0.81 < 0.92"
    assert table3.PAPER == {"speed": 0.97}
    assert pushes.paper_claim() == "6 of 6 recovered" and pushes.PAPER["force"] == 200 and pushes.PAPER[
        "duration"] == 0.2 and pushes.PAPER["times"] == {"fast": 5.1, "normal": 4.0, "slow": 5.8}
    assert uncertainty.paper_claim() == "92 of 100 walked; 8 falls, all in the starting steps"
    assert uncertainty.PAPER["sigma"] == 0.1
    assert speed_range.paper_claim() == "0.6-1.2 m/s"
    assert slopes.paper_changes() == "Table III with th_b 80/90, th_a 15, th_l 128, k_d3 50"
    # the slope runs use the claim's numbers (one definition)
    up = next(c for c in slopes.SLOPE_CASES if c.key == "uphill")
    assert (up.slope_deg, up.th_b) == (5.0, 80.0)
    assert slopes.slope_overrides(up) == {"th_b": 80.0, "k_d3@1": 50.0, "k_d3@2": 50.0, "th_l@2": 128.0,
                                          "th_l@3": 128.0, "th_a@3": 15.0}


def _gaits(mode_speeds: dict[str, float | None], cost: float = 1.0) -> GaitsResult:
    """Gaits at these speeds, each at `cost` times the paper's c_mt."""
    runs = tuple(GaitRun(GAITS[k], "ideal", summary("fell", 0.0) if v is None else
                         summary(speed=v, cot=cost * GAITS[k].paper["cot"]))
                 for k, v in mode_speeds.items())
    return GaitsResult("speeds", 10.0, ("ideal",), runs)


def test_speed_verdicts():
    ok = _gaits({"slow": 0.70, "normal": 0.80, "fast": 0.95})
    assert speeds.verdict(ok, "ideal").passed is True
    assert speeds.order_verdict(ok, "ideal").text == "in order"
    swapped = _gaits({"slow": 0.80, "normal": 0.75, "fast": 0.95})  # normal slower than slow: not in order
    v = speeds.verdict(swapped, "ideal")
    assert v.passed is False and v.text.endswith("not in order")
    slow = _gaits({"slow": 0.70, "normal": 0.70, "fast": 0.95})  # normal 14 % slow
    assert "normal: speed differs by -14 %, c_mt matches (+0 %)" in speeds.verdict(slow, "ideal").text
    cheap = _gaits({"slow": 0.70, "normal": 0.80, "fast": 0.95}, cost=0.75)  # the right speeds, a quarter cheaper
    v = speeds.verdict(cheap, "ideal")
    assert v.passed is False and "normal: speed matches (-1 %), c_mt differs by -25 %" in v.text
    t3 = GaitsResult("table3", 10.0, ("ideal",), (GaitRun(GAITS["table3"], "ideal", summary(speed=1.0)),))
    assert table3.verdict(t3, "ideal").text == "matches (+3 %)"


def _push_result(recovered: list[bool]) -> pushes.PushesResult:
    runs = tuple(pushes.PushRun(c, "joints", summary(), Recovery(ok, 0.0, 0.0, 0.05, 15, 25))
                 for c, ok in zip(pushes.paper_cases(), recovered))
    return pushes.PushesResult(25.0, 10.0, ("joints",), {}, runs)


def test_push_verdicts():
    assert pushes.verdict(_push_result([True] * 6), "joints").text == "matches"
    v = pushes.verdict(_push_result([True] * 5 + [False]), "joints")
    assert (v.passed, v.text) == (False, "differs: 5 of 6")


def _uncertainty(walked: int, total: int, nominal="walking") -> uncertainty.UncertaintyResult:
    trials = tuple(uncertainty.Trial(i, ModelDraw(0.1, i), 0, 1.0, summary("walking" if i < walked else "fell"))
                   for i in range(total))
    return uncertainty.UncertaintyResult("joints", GAITS["normal"], 0.1, 0, 10.0, summary(nominal), trials)


def test_uncertainty_verdicts():
    assert uncertainty.verdict(_uncertainty(90, 100)).text == "matches (>= 90 %)"
    assert uncertainty.verdict(_uncertainty(89, 100)).text == "differs: 89 of 100"
    v = uncertainty.verdict(_uncertainty(100, 100, nominal="fell"))
    assert v.passed is None and v.text.startswith("not meaningful")


def test_an_uncertainty_run_that_raised_is_an_error_not_a_fall():
    """Of 100 runs, 95 walked, 3 fell and 2 raised (status 'error'): 3 falls and 2 errors, the verdict not
    judged (an exception is not physics: it neither walks nor falls)."""
    trials = tuple(uncertainty.Trial(i, ModelDraw(0.1, i), 0, 1.0,
                                     summary("walking" if i < 95 else "fell" if i < 98 else "error"))
                   for i in range(100))
    res = uncertainty.UncertaintyResult("joints", GAITS["normal"], 0.1, 0, 10.0, summary("walking"), trials)
    assert (res.walked, res.falls, res.errors, len(res.fall_times())) == (95, 3, 2, 3)
    v = uncertainty.verdict(res)
    assert v.passed is None and v.text == "not judged: 2 of 100 runs raised (errors, not falls)"


def test_speed_range_verdicts():
    def result(points):
        pts = tuple(speed_range.SweepPoint("k", {"k_d2@1": float(i)}, "ideal", summary(speed=v), True)
                    for i, v in enumerate(points))
        return speed_range.SpeedRangeResult(10.0, "normal", ("ideal",), speed_range.QUICK_SWEEPS, pts)

    v = speed_range.verdict(result([0.63, 0.9, 1.14]), "ideal")
    assert (v.passed, v.text) == (True, "low end +5 %, high end -5 %")
    assert speed_range.verdict(result([0.7, 0.9]), "ideal").passed is False
    empty = speed_range.verdict(result([]), "ideal")
    assert empty.passed is None and empty.text == "no stable point" and math.isnan(result([]).speed_range("ideal")[0])


def test_slope_verdicts():
    def result(walks: dict[str, bool]):
        runs = tuple(slopes.SlopeRun(c, "ideal", None, None, summary("walking" if walks[c.key] else "fell"))
                     for c in slopes.SLOPE_CASES)
        return slopes.SlopesResult(10.0, ("ideal",), runs)

    every = dict.fromkeys(("uphill", "downhill", "level_80", "level_90"), True)
    assert slopes.verdict(result(every), "ideal").text == "matches"
    assert slopes.verdict(result({**every, "downhill": False}), "ideal").text == "differs"
    assert slopes.level_verdict(result({**every, "level_90": False}), "ideal").passed is False


def test_a_reproduction_names_every_rollout_that_raised():
    """`Reproduction.raised` finds the summaries with status 'error' wherever they sit in the results (a
    push run's summary, a reference in a dict, an uncertainty trial), each once, and nothing else."""
    from walktune.experiments.suite import Reproduction, Settings

    pushed = _push_result([True] * 6)
    bad = RolloutSummary("normal forward push (joints)", "error", "ValueError: boom", 0.0, {"status": "error"})
    runs = (pushed.runs[0].__class__(pushed.runs[0].case, "joints", bad, pushed.runs[0].recovery), *pushed.runs[1:])
    pushes_res = pushes.PushesResult(25.0, 10.0, ("joints",), {("normal", "joints"): bad}, runs)
    unc = _uncertainty(95, 100)
    trials = (*unc.trials[:99], uncertainty.Trial(99, ModelDraw(0.1, 99), 0, 1.0, summary("error")))
    unc = uncertainty.UncertaintyResult("joints", GAITS["normal"], 0.1, 0, 10.0, summary("walking"), trials)
    rep = Reproduction(settings=Settings(), results={"pushes": pushes_res, "uncertainty": unc})
    found = rep.raised()
    assert [(name, s.label) for name, s in found] == [("pushes", "normal forward push (joints)"), ("uncertainty", "x")]
    assert Reproduction(settings=Settings(), results={"pushes": _push_result([False] * 6)}).raised() == []


def test_reproduce_exits_1_naming_a_rollout_that_raised(monkeypatch, capsys, tmp_path):
    """`walktune reproduce` writes its report, then one stderr line naming the first rollout that raised and
    exit status 1 (the suite's run is replaced by a result holding one: the simulator would need a bug)."""
    import walktune.experiments.suite as suite
    from walktune.cli import main

    bad = uncertainty.Trial(0, ModelDraw(0.1, 0), 0, 1.0,
                            RolloutSummary("trial 0", "error", "ValueError: boom", 0.0, {"status": "error"}))
    unc = uncertainty.UncertaintyResult("joints", GAITS["normal"], 0.1, 0, 10.0, summary("walking"), (bad,))

    def fake_reproduce(settings, out, progress=False):
        return suite.Reproduction(settings=settings, results={"uncertainty": unc}), out / "REPORT.md"

    monkeypatch.setattr(suite, "reproduce", fake_reproduce)
    assert main(["reproduce", "--only", "uncertainty", "--out", str(tmp_path / "r"), "--no-progress"]) == 1
    out, err = capsys.readouterr()
    assert "wrote " in out
    assert err == ("walktune: error: 1 rollouts raised (errors, not falls: the verdicts they enter are not to be"
                   " trusted): uncertainty: trial 0: ValueError: boom\n")
