"""IPOPT's share of the --max-time budget (`walktune.optimize.budget.ipopt_time`), against the clock."""
from __future__ import annotations

import time

import pytest

from walktune.optimize.budget import Deadline, TimeBudgetExceeded, ipopt_time


def test_without_a_budget_ipopt_has_no_time_limit():
    assert ipopt_time(Deadline.after(None), reserve=1e9, after="start gait") is None


def test_ipopt_gets_what_the_deadline_leaves_after_the_reserve():
    before = time.monotonic()
    deadline = Deadline(100.0, before + 100.0)
    got = ipopt_time(deadline, reserve=30.0, after="start gait")
    after = time.monotonic()
    assert got is not None
    # remaining() is read between the two clock readings: 100 - 30 - (elapsed)
    assert before + 70.0 - after <= got <= 70.0


@pytest.mark.parametrize("reserve", [50.0, 50.0 + 1e-6, 1e3])
def test_a_budget_that_cannot_hold_the_reserve_is_one_line_naming_it(reserve):
    deadline = Deadline(50.0, time.monotonic() + 50.0, "--max-time")
    with pytest.raises(TimeBudgetExceeded) as err:
        ipopt_time(deadline, reserve=reserve, after="start gait and its fixed point")
    msg = str(err.value)
    assert "\n" not in msg
    assert msg == (f"--max-time 50 s: too little left for IPOPT after the start gait and its fixed point (the"
                   f" verification needs about {reserve:.0f} s); nothing written")


def test_an_expired_deadline_leaves_nothing_even_without_a_reserve():
    deadline = Deadline(1.0, time.monotonic() - 1.0, "--budget")
    with pytest.raises(TimeBudgetExceeded, match="^--budget 1 s: too little left for IPOPT after the guess"):
        ipopt_time(deadline, reserve=0.0, after="guess")
