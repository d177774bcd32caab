"""MSS report: metrics on synthetic results with known answers, missing components, figures, wire frame."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from components.actuator.geometry import mss_linear_actuator
from components.actuator.sizing import TABLE_5_2
from components.common.tunnel import store_rotation
from components.mss.report import NOT_RECORDED, compute_metrics, report, thesis_case
from components.mss.wireframe import STORE_NOSE, STORE_TAIL, arm_wireframe
from components.plant.core import PlantCore
from components.plant.model import ArmModel
from components.plant.parameters import MSS_LINKS
from cosim.results import Results

DEG = math.pi / 180.0
H = 1e-3
TIME = np.round(np.arange(0.0, 0.5 + H / 2, H), 12)  # 0 ... 0.5 s, 501 rows
CASE3 = (2.2, 2.0, 0.75, -20 * DEG, 30 * DEG, 0.0)


def make_results(columns: dict[str, np.ndarray], time: np.ndarray = TIME) -> Results:
    names = list(columns)
    data = np.column_stack([np.broadcast_to(np.asarray(columns[n], dtype=float), time.shape) for n in names])
    return Results(time.copy(), data, names, [""] * len(names))


def vector(base: str, values: np.ndarray) -> dict[str, np.ndarray]:
    """Columns ``base[1]``.. from an (rows, n) array."""
    return {f"{base}[{i + 1}]": values[:, i] for i in range(values.shape[1])}


def case3_joint_positions(time: np.ndarray = TIME) -> np.ndarray:
    q0 = PlantCore().set_pose(CASE3)
    return q0 + np.outer(time, [0.1, -0.2, -0.3, 0.2, 0.3, 0.5])


AMPLITUDES = np.array([0.5, -0.25, 0.125, 0.04, -0.02, 0.01])  # N, N, N, N m, N m, N m


def sine_wrench_columns(measured: str = "plant.w_bal") -> dict[str, np.ndarray]:
    # 5 Hz: the sine peaks at t = 0.05 s, a grid point; w_des is not zero so that the difference matters
    desired = np.column_stack([np.full_like(TIME, 10.0 * (i + 1)) for i in range(6)])
    error = np.outer(np.sin(2 * math.pi * 5.0 * TIME), AMPLITUDES)
    return {**vector("controller.w_des", desired), **vector(measured, desired + error)}


# ------------------------------------------------------------ force error
def test_force_and_torque_errors_are_the_sine_amplitudes():
    metrics = compute_metrics(make_results(sine_wrench_columns()))
    force = metrics["force_error"]
    assert force["source"] == "plant.w_bal - controller.w_des"
    got = [force["max_abs_force_N"][a] for a in ("Fx", "Fy", "Fz")] + \
          [force["max_abs_torque_Nm"][a] for a in ("Mx", "My", "Mz")]
    np.testing.assert_allclose(got, np.abs(AMPLITUDES), rtol=1e-12)
    assert force["max_force_N"] == pytest.approx(0.5, rel=1e-12)
    assert force["max_torque_Nm"] == pytest.approx(0.04, rel=1e-12)
    assert force["at_time_s"]["Fx"] == pytest.approx(0.05)
    assert force["max_force_norm_N"] == pytest.approx(math.sqrt(0.5**2 + 0.25**2 + 0.125**2), rel=1e-12)


def test_force_error_falls_back_to_the_measured_wrench_then_the_controller_error():
    measured = compute_metrics(make_results(sine_wrench_columns("balance.w_meas")))["force_error"]
    assert measured["source"] == "balance.w_meas - controller.w_des"
    assert measured["max_force_N"] == pytest.approx(0.5, rel=1e-12)
    own = compute_metrics(make_results(vector("controller.w_err", np.outer(TIME, AMPLITUDES))))["force_error"]
    assert own["source"] == "controller.w_err"
    assert own["max_abs_torque_Nm"]["Mx"] == pytest.approx(0.04 * 0.5, rel=1e-12)
    none = compute_metrics(make_results(vector("plant.w_bal", np.ones((len(TIME), 6)))))["force_error"]
    assert none == {"source": NOT_RECORDED}


# ------------------------------------------------------- trajectory error
def pose_columns(offset_rate=(0.01, -0.02, 0.03), yaw_offset=2 * DEG) -> dict[str, np.ndarray]:
    free = np.column_stack([2.2 + 0.5 * TIME, 2.0 + 0 * TIME, 0.75 - 4.9 * TIME**2,
                            -20 * DEG + 0.3 * TIME, 30 * DEG - 0.4 * TIME, 0.2 * TIME])
    captive = free.copy()
    captive[:, :3] += np.outer(TIME, offset_rate)
    captive[:, 3] += yaw_offset
    return {**vector("plant.pose", captive), **vector("freeflight.pose", free)}


def test_position_and_attitude_errors_against_free_flight():
    metrics = compute_metrics(make_results(pose_columns()))["trajectory_error"]
    assert metrics["compared_at"] == "every recorded row"
    position = metrics["max_abs_position_m"]
    np.testing.assert_allclose([position["x"], position["y"], position["z"]], [0.005, 0.01, 0.015], rtol=1e-9)
    assert metrics["max_position_m"] == pytest.approx(0.5 * math.sqrt(0.01**2 + 0.02**2 + 0.03**2), rel=1e-9)
    assert metrics["max_position_at_s"] == pytest.approx(0.5)
    attitude = metrics["max_abs_attitude_deg"]
    assert attitude["yaw"] == pytest.approx(2.0, rel=1e-9)
    assert attitude["pitch"] == pytest.approx(0.0, abs=1e-9) and attitude["roll"] == pytest.approx(0.0, abs=1e-9)
    # a yaw offset is a turn about the tunnel vertical: the rotation between the attitudes is that angle
    assert metrics["max_attitude_deg"] == pytest.approx(2.0, rel=1e-6)


def test_attitude_error_wraps_across_180_degrees_and_measures_the_true_rotation():
    free = np.tile([2.2, 2.0, 1.0, 179.5 * DEG, 10 * DEG, 170 * DEG], (len(TIME), 1))
    captive = free.copy()
    captive[:, 3] = -179.5 * DEG  # one degree away, across the cut
    captive[:, 5] = 175 * DEG
    metrics = compute_metrics(make_results({**vector("plant.pose", captive),
                                            **vector("freeflight.pose", free)}))["trajectory_error"]
    assert metrics["max_abs_attitude_deg"]["yaw"] == pytest.approx(1.0, rel=1e-9)
    assert metrics["max_abs_attitude_deg"]["roll"] == pytest.approx(5.0, rel=1e-9)
    relative = store_rotation(*free[0, 3:]).T @ store_rotation(*captive[0, 3:])
    expected = math.degrees(math.acos(0.5 * (np.trace(relative) - 1.0)))
    assert metrics["max_attitude_deg"] == pytest.approx(expected, rel=1e-9)
    assert 1.0 < expected < 6.0


def test_a_slower_free_flight_is_compared_at_its_own_communication_points():
    truth = lambda t: np.column_stack([1.0 + 2.0 * t, 0 * t + 2.0, 1.0 - t, 0 * t, 0 * t, 0 * t])  # noqa: E731
    step = 5e-3
    # stepped from t to t + 5 ms at once, its outputs hold the end-of-step values in between
    ahead = np.ceil(np.round(TIME / step, 9)) * step
    columns = {**vector("plant.pose", truth(TIME)), **vector("freeflight.pose", truth(ahead))}
    summary = {"start_time": 0.0, "components": {"freeflight": {"step": step}, "plant": {"step": H}}}
    metrics = compute_metrics(make_results(columns), summary)["trajectory_error"]
    assert metrics["compared_rows"] == 101
    assert metrics["max_position_m"] == pytest.approx(0.0, abs=1e-12)
    unaware = compute_metrics(make_results(columns))["trajectory_error"]
    assert unaware["max_position_m"] == pytest.approx(0.004 * math.sqrt(5.0), rel=1e-6)  # held values run 4 ms ahead


# -------------------------------------------------------------- actuators
def test_actuator_peaks_against_table_5_2():
    q = case3_joint_positions()
    columns: dict[str, np.ndarray] = vector("plant.q", q)
    peaks = {j: 0.8 * TABLE_5_2[j][0] for j in range(1, 7)}  # in the Table 5.2 quantity
    powers = {j: 1.2 * TABLE_5_2[j][1] for j in range(1, 7)}
    shape = np.sin(2 * math.pi * 5.0 * TIME)
    for j in range(1, 7):
        columns[f"act{j}.effort"] = 0.001 * shape  # joint efforts; the rod forces are recorded separately
        columns[f"act{j}.power"] = -powers[j] * shape  # braking peaks count
        columns[f"act{j}.rod_force"] = peaks[j] * shape if j in (1, 2, 5) else 0 * shape
        columns[f"act{j}.saturated"] = 0 * shape
    columns["act3.effort"] = peaks[3] * shape
    columns["act4.effort"] = peaks[4] * shape
    columns["act6.effort"] = peaks[6] * shape
    joints = compute_metrics(make_results(columns))["actuators"]["joints"]
    for j in range(1, 7):
        entry = joints[str(j)]
        assert entry["peak_effort"] == pytest.approx(peaks[j], rel=1e-12)
        assert entry["effort_ratio"] == pytest.approx(0.8, rel=1e-12)
        assert entry["peak_power_W"] == pytest.approx(powers[j], rel=1e-12)
        assert entry["power_ratio"] == pytest.approx(1.2, rel=1e-12)
        assert entry["effort_unit"] == ("N.m" if j in (4, 6) else "N")
    assert joints["1"]["drive_source"] == "act1.rod_force"


def test_without_actuators_demands_are_used_and_converted_to_rod_forces():
    q = case3_joint_positions()
    rate = np.tile([0.1, -0.2, -0.3, 0.2, 0.3, 0.5], (len(TIME), 1))
    tau = np.outer(1.0 + TIME, [300.0, -200.0, 700.0, 40.0, 150.0, 0.5])
    columns = {**vector("plant.q", q), **vector("plant.qd", rate), **vector("controller.tau", tau)}
    metrics = compute_metrics(make_results(columns))["actuators"]
    assert metrics["source"] == "controller"
    joints = metrics["joints"]
    # Rod force from virtual work: F dL = tau dq, with dL/dq by a central difference of the rod length
    geometry = mss_linear_actuator(1)
    arm = (geometry.length(q[-1, 0] + 1e-6) - geometry.length(q[-1, 0] - 1e-6)) / 2e-6
    assert joints["1"]["peak_effort"] == pytest.approx(abs(tau[-1, 0] / arm), rel=1e-6)
    assert joints["3"]["peak_effort"] == pytest.approx(700.0 * 1.5, rel=1e-12)
    assert joints["3"]["peak_power_W"] == pytest.approx(700.0 * 1.5 * 0.3, rel=1e-12)
    assert joints["3"]["power_source"] == "effort * plant.qd"


# --------------------------------------------------------------- validity
def flag_columns() -> dict[str, np.ndarray]:
    columns = {"balance.overload": 0 * TIME, "plant.in_workspace": 1 + 0 * TIME,
               "plant.margin_workspace": 0.3 - TIME, "plant.margin_joint": 0.4 - 0.5 * TIME}
    columns.update({f"act{j}.saturated": 0 * TIME for j in range(1, 7)})
    return columns


def test_a_clean_run_is_valid_and_each_flag_invalidates_it():
    clean = compute_metrics(make_results(flag_columns()), {"status": "completed"})
    assert clean["valid"] is True and clean["validity"]["reasons"] == [] and clean["validity"]["unchecked"] == []
    assert clean["validity"]["joint_margin_min"] == pytest.approx(0.15)
    assert clean["validity"]["workspace_margin_min_m"] == pytest.approx(-0.2)  # the latched flag decides
    for name, bad, reason in (("balance.overload", TIME > 0.3, "balance_overload"),
                              ("act5.saturated", TIME > 0.4, "saturated_joints"),
                              ("plant.in_workspace", TIME < 0.45, "workspace_exit"),
                              ("plant.margin_joint", -0.01 + 0 * TIME, "joint_margin_min")):
        columns = flag_columns()
        columns[name] = bad.astype(float) if bad.dtype == bool else bad
        metrics = compute_metrics(make_results(columns), {"status": "completed"})
        assert metrics["valid"] is False and metrics["validity"]["reasons"] == [reason]
    columns = flag_columns()
    columns["act2.saturated"] = (TIME > 0.1).astype(float)
    columns["act6.saturated"] = (TIME > 0.2).astype(float)
    assert compute_metrics(make_results(columns))["validity"]["saturated_joints"] == [2, 6]
    assert compute_metrics(make_results(flag_columns()), {"status": "failed"})["validity"]["reasons"] == ["run failed"]


def test_missing_components_are_reported_not_recorded():
    metrics = compute_metrics(make_results(vector("plant.q", case3_joint_positions())), {"status": "completed"})
    json.dumps(metrics, allow_nan=False)
    assert metrics["force_error"]["source"] == NOT_RECORDED
    assert metrics["trajectory_error"]["source"] == NOT_RECORDED
    assert metrics["trajectory_error"]["missing"] == ["plant.pose", "freeflight.pose"]
    assert metrics["actuators"]["source"] == NOT_RECORDED
    assert metrics["actuators"]["joints"]["4"]["peak_effort"] == NOT_RECORDED
    validity = metrics["validity"]
    assert validity["balance_overload"] == validity["saturated_joints"] == validity["workspace_exit"] == NOT_RECORDED
    assert validity["valid"] is True
    assert validity["unchecked"] == ["balance_overload", "saturated_joints", "workspace_exit", "joint_margin_min"]


def test_store_inertia_reports_the_believed_moments_at_the_start_and_the_end():
    n = len(TIME)
    moments = np.outer(np.ones(n), [0.0066, 0.319, 0.319])
    moments[n // 2:] = [0.0053, 0.2888, 0.2887]  # e.g. identified half way
    metrics = compute_metrics(make_results(vector("controller.store_inertia_est", moments)), {"status": "completed"})
    inertia = metrics["store_inertia"]
    np.testing.assert_allclose(inertia["start_kg_m2"], [0.0066, 0.319, 0.319])
    np.testing.assert_allclose(inertia["end_kg_m2"], [0.0053, 0.2888, 0.2887])
    np.testing.assert_allclose(inertia["end_over_start"], [0.0053 / 0.0066, 0.2888 / 0.319, 0.2887 / 0.319])
    unrecorded = make_results(vector("plant.q", case3_joint_positions()))
    assert compute_metrics(unrecorded, {"status": "completed"})["store_inertia"] == NOT_RECORDED


def test_thesis_case_is_read_from_the_scenario_name():
    assert thesis_case({"name": "case3-realistic"}) == 3
    assert thesis_case({"name": "Case 1"}) == 1
    assert thesis_case({"name": "case12"}) is None and thesis_case({"name": "coupled"}) is None
    metrics = compute_metrics(make_results(sine_wrench_columns()), {"name": "case2-ideal"})
    assert metrics["thesis"]["case"] == 2
    assert metrics["thesis"]["force_error_ratio"] == pytest.approx(0.5 / 0.6)


# ----------------------------------------------------------------- figures
def full_columns() -> dict[str, np.ndarray]:
    columns = {**sine_wrench_columns(), **pose_columns(), **flag_columns(),
               **vector("plant.q", case3_joint_positions()), **vector("controller.tau", np.ones((len(TIME), 6)))}
    for j in range(1, 7):
        columns[f"act{j}.effort"] = np.sin(TIME)
        columns[f"act{j}.power"] = np.cos(TIME)
    return columns


def test_report_writes_the_figures_and_returns_json(tmp_path):
    metrics = report(make_results(full_columns()), {"name": "case1", "status": "completed"}, tmp_path, plots=True)
    expected = {"wireframe.png", "wrench_error.png", "trajectory.png", "trajectory_error.png",
                "actuators.png", "actuator_power.png"}
    assert {p.rpartition("/")[2] for p in metrics["plots"]} == expected
    for name in expected:
        assert (tmp_path / "plots" / name).stat().st_size > 10_000
    json.dumps(metrics, allow_nan=False)
    assert report(make_results(full_columns()), {}, tmp_path / "none", plots=False).get("plots") is None
    assert not (tmp_path / "none").exists()


def test_report_draws_only_what_was_recorded(tmp_path):
    metrics = report(make_results(vector("plant.q", case3_joint_positions())), None, tmp_path)
    assert metrics["plots"] == ["plots/wireframe.png"]


# -------------------------------------------------------------- wire frame
def dh_chain(q: np.ndarray, base: np.ndarray) -> list[np.ndarray]:
    """Joint and DH frame origins by the standard DH product, written out with numpy."""
    def rz(t, d):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, d], [0, 0, 0, 1.0]])

    def rx(a, alpha):
        c, s = math.cos(alpha), math.sin(alpha)
        return np.array([[1, 0, 0, a], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    frame = np.eye(4)
    frame[:3, 3] = base
    points = [frame[:3, 3].copy()]
    frames = []
    for link, qi in zip(MSS_LINKS, q):
        theta, d = (link.theta, link.d + qi) if link.prismatic else (link.theta + qi, link.d)
        frame = frame @ rz(theta, d)
        points.append(frame[:3, 3].copy())
        frame = frame @ rx(link.a, link.alpha)
        points.append(frame[:3, 3].copy())
        frames.append(frame)
    return points, frames[-1]


def test_wireframe_points_are_the_dh_chain_and_the_store_sits_on_the_balance():
    arm = ArmModel()
    plant = PlantCore(arm)
    for q in case3_joint_positions()[::100]:
        frame = arm_wireframe(arm, q)
        points, tip = dh_chain(q, arm.base_position)
        np.testing.assert_allclose(frame.points, np.array(points), atol=1e-12)
        plant.reset(q)
        np.testing.assert_allclose(frame.balance, plant.pose[:3], atol=1e-12)
        np.testing.assert_allclose(frame.point("dh6"), plant.pose[:3], atol=1e-12)  # balance centre at the tip
        nose_axis = tip[:3, 2]  # store x axis = DH frame 6 z axis
        np.testing.assert_allclose(frame.store[0], tip[:3, 3] + STORE_NOSE * nose_axis, atol=1e-12)
        np.testing.assert_allclose(frame.store[1], tip[:3, 3] - STORE_TAIL * nose_axis, atol=1e-12)
    shifted = arm_wireframe(arm, q, offset=(0.0, 0.0, 0.25))
    np.testing.assert_allclose(shifted.points - frame.points, np.tile([0.0, 0.0, 0.25], (13, 1)), atol=1e-12)


def test_report_hook_loads_by_name():
    from cosim.system import load_report

    assert load_report("components.mss.report:report") is report
