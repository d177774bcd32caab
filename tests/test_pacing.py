"""Real-time pacing: never ahead of the wall clock; late steps are counted, with how late.

Lower bounds on wall time are exact (a paced step cannot be released before
its deadline); lateness is checked against work injected on purpose, with
margins for a shared machine.
"""

from __future__ import annotations

import csv
import json
import time

import pytest

from cosim import run
from cosim.cli import main
from cosim.pacing import RealTimePacer


def test_steps_are_never_released_before_their_deadline():
    pacer = RealTimePacer(1.0)
    h = 0.005
    pacer.start(2.0)  # the simulation starts at t = 2 s
    t0 = time.perf_counter()
    released = []
    for k in range(1, 21):
        pacer.pace(2.0 + k * h)
        released.append(time.perf_counter() - t0)
    assert all(r >= k * h - 1e-6 for k, r in zip(range(1, 21), released))
    report = pacer.report()
    assert report["steps"] == 20 and report["factor"] == 1.0
    # an idle loop waits for the clock (how much of the 0.1 s is waiting depends on the machine's load)
    assert 0.0 < report["waited_s"] <= released[-1]


def test_factor_two_runs_twice_as_fast_as_the_clock():
    pacer = RealTimePacer(2.0)
    pacer.start(0.0)
    t0 = time.perf_counter()
    for k in range(1, 11):
        pacer.pace(k * 0.01)
    assert time.perf_counter() - t0 >= 10 * 0.01 / 2.0 - 1e-6


def test_a_slow_step_and_the_steps_that_catch_up_are_overruns():
    """Budget 20 ms per step; step 10 works 80 ms: it is 60 ms late, step 11 40 ms, step 12 20 ms.

    The times are long enough that a loaded machine's scheduling jitter
    (a few ms, seen in CI at the former 5 ms budget) stays within the tolerance.
    """
    pacer = RealTimePacer(1.0)
    h = 0.020
    pacer.start(0.0)
    for k in range(20):
        if k == 10:
            time.sleep(0.080)
        pacer.pace((k + 1) * h)
    late = {o.step: o.late for o in pacer.overruns}
    assert {10, 11, 12} <= set(late)
    assert late[10] >= 0.060 and late[11] >= 0.040 and late[12] >= 0.020
    assert late[10] - late[11] == pytest.approx(h, abs=0.010)  # the schedule is absolute
    report = pacer.report()
    assert report["overruns"] == len(late) and report["max_overrun_s"] == max(late.values())
    assert report["first_overruns"][0][:2] == [min(late), (min(late) + 1) * h]


@pytest.mark.parametrize("factor", [0, -1.0, float("nan"), float("inf"), "fast"])
def test_bad_factors_are_refused(factor):
    with pytest.raises(ValueError, match="the real-time factor must be a positive number"):
        RealTimePacer(factor)


def test_run_reports_overruns_of_slow_fmu_steps(cfmu, scenario, tmp_path):
    """Doomed in mode 4 sleeps 30 ms in each step after 0.055 s; the budget is 10 ms."""
    cfmu("Doomed", 2, as_="slow.fmu")
    path = scenario("""
        experiment: {stop: 0.1, step: 0.01}
        components:
          s: {fmu: slow.fmu, parameters: {fail_time: 0.055, mode: 4, delay: 0.03}}
    """)
    t0 = time.perf_counter()
    res = run(path, tmp_path / "o", realtime=1.0)
    assert time.perf_counter() - t0 >= 0.1
    assert res.summary.status == "completed"
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    rt = s["realtime"]
    assert rt["steps"] == 10 and rt["factor"] == 1.0
    with open(tmp_path / "o" / "realtime.csv", newline="") as f:
        rows = {int(r["step"]): float(r["late_s"]) for r in csv.DictReader(f)}
    assert {5, 6, 7, 8, 9} <= set(rows) and rt["overruns"] == len(rows)
    assert rows[9] >= 5 * 0.02 and rt["max_overrun_s"] == pytest.approx(max(rows.values()))


def test_cli_realtime_option(cfmu, scenario, tmp_path, capsys):
    cfmu("Lag", 2, as_="l.fmu")
    path = scenario("""
        experiment: {stop: 0.05, step: 0.01}
        components:
          l: {fmu: l.fmu}
    """)
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--no-plots", "--realtime"]) == 0
    out = capsys.readouterr().out
    assert "real time x1: " in out and " of 5 steps overran" in out
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["realtime"]["factor"] == 1.0
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--no-plots", "--realtime", "0"]) == 2
    assert capsys.readouterr().err == f"cosim: error: {path}: --realtime 0: the factor must be a positive number\n"
    res = run(path, tmp_path / "p")
    assert res.summary.realtime is None and not (tmp_path / "p" / "realtime.csv").exists()
