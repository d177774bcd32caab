"""Safe termination of the MSS: braking rates, stopping distances, braking on the plant, Case 3.

References: the braking rate is checked against its definition (the efforts
at the largest rate touch a drive limit, a larger rate exceeds one); the
stopping distance of the proportional brake a = -r v under a zero-order
hold of h is the geometric series sum_k v0 (1 - r h)^k h (1 - r h / 2)
= v0 (1/r - h/2), checked on the plant core (its own integrator, no
friction, no aerodynamic load); Case 3 is run past the time its free flight
crosses the pitch limit (0.122 s, scenarios/case3-realistic.yaml).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from components.mss.termination import BrakingPlanner, main
from components.plant.core import PlantCore
from components.plant.friction import NO_FRICTION
from components.plant.parameters import JOINT_LIMITS

CASE3_POSE = (2.2, 2.0, 0.75, -0.3490658503988659, 0.5235987755982988, 0.0)
UPPER = np.array(JOINT_LIMITS.upper)
LOWER = np.array(JOINT_LIMITS.lower)
# Drives able to follow the Case 3 free flight: 1.2 x the peaks that run needed up to 0.12 s
# (act<j>.rod_force for joints 1, 2, 5, act<j>.effort otherwise), and at least the default sizing.
CASE3_DRIVES = [211_680.0, 66_564.0, 8_605.0, 660.0, 3_262.0, 12.0]


@pytest.fixture(scope="module")
def q0() -> np.ndarray:
    return PlantCore(friction=NO_FRICTION).set_pose(CASE3_POSE)


def test_the_braking_rate_is_the_largest_the_drives_allow(q0):
    planner = BrakingPlanner(effort_max=CASE3_DRIVES, braking_share=0.5)
    v = np.array([0.3, -1.0, 0.8, 2.0, 3.0, -4.0])
    lo, hi = planner.rate_bounds(q0, v)
    assert 0.0 <= lo < hi < math.inf
    limit = 0.5 * planner.joint_effort_max(q0)

    def usage(r):
        return np.max(np.abs(planner.arm.rnea(q0, v, -r * v)) / limit)

    assert usage(hi) == pytest.approx(1.0, rel=1e-9)
    assert usage(1.01 * hi) > 1.0 and usage(0.99 * hi) < 1.0


def test_a_joint_near_its_limit_triggers_when_it_can_no_longer_stop(q0):
    planner = BrakingPlanner(effort_max=CASE3_DRIVES)
    q = q0.copy()
    q[4] = UPPER[4] - 0.1  # pitch joint 0.1 rad below its upper limit
    for speed in (0.2, 1.0, 3.0, -3.0):
        v = np.zeros(6)
        v[4] = speed
        lo, hi = planner.rate_bounds(q, v)
        left = (UPPER[4] - q[4] if speed > 0 else q[4] - LOWER[4]) - 0.01
        need = abs(speed) * (0.02 + 1.0 / hi)
        trigger = planner.check(q, v)
        assert (trigger is not None) == (need >= left), speed
        if trigger is not None:
            assert trigger.joint == 5 and trigger.stopping_distance == pytest.approx(need)
            assert trigger.stroke_left == pytest.approx(left) and "joint 5 (pitch)" in trigger.sentence()
    assert planner.check(q, np.zeros(6)) is None


def test_drives_too_weak_to_hold_the_arm_trigger_at_once(q0):
    planner = BrakingPlanner(effort_max=[1.0] * 6)  # 1 N rods cannot hold the arm against gravity
    lo, hi = planner.rate_bounds(q0, np.full(6, 0.01))
    assert hi < lo
    trigger = planner.check(q0, np.full(6, 0.01))
    assert trigger is not None and trigger.braking_rate == 0.0 and trigger.stopping_distance == math.inf


def test_braking_stops_the_plant_as_the_geometric_series_says(q0):
    """r = 1/braking_time = 50 1/s (the drives are ample), h = 1 ms: each joint travels v0 (1/r - h/2)."""
    plant = PlantCore(friction=NO_FRICTION)
    v0 = np.array([0.2, -0.3, 0.5, 1.0, 2.0, -1.5])
    plant.reset(q0, v0)
    planner = BrakingPlanner(effort_max=[1e7] * 6, braking_time=0.02)
    h = 1e-3
    for _ in range(400):
        plant.step(h, planner.braking_efforts(plant.q, plant.v))
    travelled = plant.q - q0
    assert np.allclose(travelled, v0 * (1 / 50 - h / 2), rtol=2e-3)  # the rest: Coriolis changes within a step
    assert np.max(np.abs(plant.v)) < 1e-6


def test_holding_keeps_the_arm_where_it_stopped(q0):
    plant = PlantCore(friction=NO_FRICTION)
    plant.reset(q0, np.zeros(6))
    planner = BrakingPlanner(effort_max=CASE3_DRIVES)
    for _ in range(300):
        plant.step(1e-3, planner.holding_efforts(plant.q, plant.v, q0))
    assert np.max(np.abs(plant.q - q0)) < 1e-9 and np.max(np.abs(plant.v)) < 1e-9


@pytest.mark.parametrize("bad, message", [
    ({"braking_share": 0.0}, "braking_share must be in (0, 1]"),
    ({"reaction_time": -1.0}, "reaction_time must be positive"),
])
def test_bad_settings_are_refused(bad, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("]", r"\]")):
        BrakingPlanner(**bad)


CASE3 = Path(__file__).resolve().parent.parent / "scenarios" / "case3-realistic.yaml"


@pytest.mark.skipif(not CASE3.exists(), reason="needs scenarios/case3-realistic.yaml")
def test_case3_ends_the_captive_phase_in_time_and_rests_inside_the_limits(tmp_path, capsys):
    from cosim import Results

    code = main([str(CASE3), "--out", str(tmp_path / "safe"), "--stop", "0.5",
                 "--effort-max", *map(str, CASE3_DRIVES)])
    out = capsys.readouterr().out
    assert code == 0, out
    s = json.loads((tmp_path / "safe" / "summary.json").read_text())
    rep = s["supervision"]["safe termination"]
    assert s["status"] == "terminated" and s["ended"]["by"] == "safe termination"
    assert rep["trigger"]["joint"] == 5 and rep["trigger_time"] < 0.122  # before the free flight's pitch limit
    assert s["ended"]["reason"].startswith(f"captive phase ended at t={rep['trigger_time']:.6g} s: joint 5 (pitch)")
    assert rep["within_limits"] and rep["rest_time"] < s["end_time"] < 0.5
    r = Results.load(tmp_path / "safe")
    q = np.column_stack([r[f"plant.q[{j}]"] for j in range(1, 7)])
    v = np.column_stack([r[f"plant.qd[{j}]"] for j in range(1, 7)])
    assert np.all(q >= LOWER) and np.all(q <= UPPER)  # checked on every recorded row
    assert np.max(np.abs(v[-1])) < 0.01
    # demands after the trigger are the supervisor's: the braking efforts, not the controller's. The
    # override acts from the controller's next step on (1 ms samples): the demand it set for the sample
    # the trigger fell in is held to that sample's end, and recorded there.
    after = r.time > rep["trigger_time"] + 1e-3 + 1e-9
    assert np.max(np.abs(r["controller.tau[5]"][after])) <= max(rep["peak_braking_effort"][4], 1e-9) + 1e-9
    assert "captive phase ended at t=" in out


@pytest.mark.skipif(not CASE3.exists(), reason="needs scenarios/case3-realistic.yaml")
def test_case3_without_termination_crosses_the_pitch_limit(tmp_path):
    from cosim import Results, build_system, load_scenario, run
    from dataclasses import replace

    scenario = load_scenario(CASE3)
    scenario = replace(scenario, experiment=replace(scenario.experiment, stop=0.14))
    run(build_system(scenario), tmp_path / "free")
    q5 = Results.load(tmp_path / "free")["plant.q[5]"]
    assert q5.max() > UPPER[4]


@pytest.mark.skipif(not CASE3.exists(), reason="needs scenarios/case3-realistic.yaml")
def test_safe_termination_from_the_scenario_file(tmp_path):
    from cosim.cli import main as cosim_main

    text = CASE3.read_text() + (
        "supervisors:\n"
        "  - use: components.mss.termination:safe_termination\n"
        f"    with: {{effort_max: {CASE3_DRIVES}}}\n")
    path = CASE3.parent / f".test-{tmp_path.name}.yaml"  # beside the original: same relative paths
    path.write_text(text)
    try:
        code = cosim_main(["run", str(path), "--out", str(tmp_path / "o"), "--stop", "0.5", "--no-plots", "-q"])
    finally:
        path.unlink()
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert code == 0 and s["status"] == "terminated" and s["ended"]["by"] == "safe termination"
    assert s["supervision"]["safe termination"]["within_limits"]
