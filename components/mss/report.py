"""Metrics of an MSS captive-trajectory run: the quantities of thesis Chapter V.

:func:`report` is the ``results.report`` hook of the MSS scenarios
(``results: {report: "components.mss.report:report"}``). It reads the
recorded series by component name (``plant``, ``controller``, ``balance``,
``freeflight``, ``act1`` ... ``act6``) and returns a JSON-serialisable dict:

``force_error``
    Largest absolute interface-wrench error per axis: forces Fx, Fy, Fz (N)
    and torques Mx, My, Mz (N m), balance axes (thesis Figs. 5.3-5.4). The
    error is the true balance wrench minus the controller's desired wrench,
    ``plant.w_bal - controller.w_des``; without ``plant.w_bal`` the measured
    one, ``balance.w_meas - controller.w_des``; without ``w_des`` the
    controller's own ``controller.w_err``. ``source`` says which.
``trajectory_error``
    Captive trajectory (``plant.pose``) against free flight
    (``freeflight.pose``): largest position error per tunnel axis and of the
    distance (m), largest attitude error per angle (yaw, pitch, roll, wrapped
    to +-180 deg) and of the rotation between the two attitudes (deg) (thesis
    Figs. 5.5-5.6). A free flight stepped at a longer step than the base step
    is compared only at its own communication points, where its outputs
    belong to the row's time.
``actuators``
    Per joint: peak |effort| and peak |power| (W) against thesis Table 5.2
    (ratio). Efforts are the delivered ``act<j>.effort``, else ``plant.tau``,
    else the demands ``controller.tau``; for the linear actuators of joints
    1, 2 and 5 the rod force (N) is compared, read from ``act<j>.rod_force``
    or converted from the joint torque with the mounting geometry. Power is
    ``act<j>.power``, else effort times joint rate.
``store_inertia``
    The store's principal moments of inertia (kg m2, balance axes) the
    controller believed at the start and at the end
    (``controller.store_inertia_est``): what an inertial tare measured, or
    what the controller identified in flight.
``validity``
    Balance overload ever, actuator saturation ever (which joints), workspace
    exit ever, smallest joint-limit margin, and ``valid``: a run that
    completed without any of them (a flag that was not recorded does not
    count against the run; it is listed under ``unchecked``).

Every metric whose inputs were not recorded says ``"not recorded"``. Values
are taken in the units the FMUs declare (SI; angles in rad).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from components.actuator.geometry import LINEAR_ACTUATOR_JOINTS, DeadCentreError, mss_linear_actuator
from components.actuator.sizing import TABLE_5_2, joint_sizing
from components.common.tunnel import store_rotation

__all__ = [
    "report", "compute_metrics", "wrench_error", "freeflight_rows", "attitude_difference", "joint_effort",
    "drive_effort", "to_drive_space", "joint_power", "recorded_series", "recorded_vector", "thesis_case",
    "NOT_RECORDED", "THESIS_CASES", "WRENCH_AXES", "POSE_AXES",
]

NOT_RECORDED = "not recorded"
WRENCH_AXES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
POSE_AXES = ("x", "y", "z", "yaw", "pitch", "roll")

THESIS_CASES: dict[int, dict[str, float]] = {
    1: {"max_force_error_N": 0.1, "max_position_error_m": 0.002},
    2: {"max_force_error_N": 0.6, "max_position_error_m": 0.14},
    3: {"max_force_error_N": 0.5, "max_position_error_m": 0.15},
}
"""Thesis Section 5.3: largest force error and the position error it caused, per case."""

_DEG = 180.0 / math.pi


# ------------------------------------------------------------------ reading
def recorded_series(results, name: str) -> np.ndarray | None:
    """The recorded column ``name`` as floats, or None if it was not recorded."""
    return np.asarray(results[name], dtype=float) if name in results else None


def recorded_vector(results, base: str, n: int = 6) -> np.ndarray | None:
    """Columns ``base[1]`` .. ``base[n]`` as an (rows, n) array, or None if any is missing."""
    columns = [recorded_series(results, f"{base}[{i}]") for i in range(1, n + 1)]
    if any(c is None for c in columns):
        return None
    return np.column_stack(columns) if columns else None


def _peak(values: np.ndarray, time: np.ndarray) -> tuple[float, float]:
    """Largest |value| and its time (NaN-safe; (nan, nan) for no rows)."""
    magnitude = np.abs(values)
    if magnitude.size == 0 or np.all(np.isnan(magnitude)):
        return math.nan, math.nan
    i = int(np.nanargmax(magnitude))
    return float(magnitude[i]), float(time[i])


def _float(x: float) -> float | None:
    """JSON has no NaN: report it as None."""
    return None if x is None or not math.isfinite(x) else float(x)


# ------------------------------------------------------------ force error
def wrench_error(results) -> tuple[np.ndarray | None, str]:
    """Interface-wrench error series (rows, 6) and the expression it came from."""
    desired = recorded_vector(results, "controller.w_des")
    if desired is not None:
        for base in ("plant.w_bal", "balance.w_meas"):
            actual = recorded_vector(results, base)
            if actual is not None:
                return actual - desired, f"{base} - controller.w_des"
    error = recorded_vector(results, "controller.w_err")
    if error is not None:
        return error, "controller.w_err"
    return None, NOT_RECORDED


def _force_metrics(results) -> dict[str, Any]:
    error, source = wrench_error(results)
    if error is None:
        return {"source": NOT_RECORDED}
    time = results.time
    if len(time) > 1:
        # The first row is the initial state, before the controller's first
        # sample has acted: its wrench error is no measure of the control.
        error, time = error[1:], time[1:]
    peaks = [_peak(error[:, i], time) for i in range(6)]
    force = {axis: _float(p[0]) for axis, p in zip(WRENCH_AXES[:3], peaks[:3])}
    torque = {axis: _float(p[0]) for axis, p in zip(WRENCH_AXES[3:], peaks[3:])}
    return {
        "source": source,
        "rows": "all but the initial one",
        "max_abs_force_N": force,
        "max_abs_torque_Nm": torque,
        "at_time_s": {axis: _float(p[1]) for axis, p in zip(WRENCH_AXES, peaks)},
        "max_force_N": _float(max((p[0] for p in peaks[:3]), default=math.nan)),
        "max_torque_Nm": _float(max((p[0] for p in peaks[3:]), default=math.nan)),
        "max_force_norm_N": _float(float(np.nanmax(np.linalg.norm(error[:, :3], axis=1))) if len(error) else math.nan),
    }


# ------------------------------------------------------- trajectory error
def freeflight_rows(results, summary: Mapping[str, Any] | None) -> np.ndarray:
    """Rows at which the free-flight outputs belong to the row's time.

    A component stepped every ``d`` base steps advances over ``[t, t + d H]``
    at once and holds its outputs in between: they are the ones of the row's
    time only at multiples of its step.
    """
    time = results.time
    rows = np.ones(len(time), dtype=bool)
    try:
        step = float(summary["components"]["freeflight"]["step"])
        start = float(summary.get("start_time", time[0] if len(time) else 0.0))
    except (KeyError, TypeError, ValueError):
        return rows
    if not step > 0.0:
        return rows
    phase = (time - start) / step
    return np.abs(phase - np.round(phase)) < 1e-6


def attitude_difference(captive: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angle-wise difference (wrapped to (-pi, pi]) and rotation angle between attitudes (rad).

    Parameters
    ----------
    captive, free
        (rows, 3) yaw, pitch, roll (rad) of the store on the MSS and in free flight.

    Returns
    -------
    tuple of numpy.ndarray
        (rows, 3) angle differences and (rows,) angle of ``R_free^T R_captive``.
    """
    wrapped = np.angle(np.exp(1j * (captive - free)))
    angle = np.empty(len(captive))
    for i, (a, b) in enumerate(zip(captive, free)):
        relative = store_rotation(*b).T @ store_rotation(*a)
        angle[i] = math.acos(min(1.0, max(-1.0, 0.5 * (float(np.trace(relative)) - 1.0))))
    return wrapped, angle


def _trajectory_metrics(results, summary) -> dict[str, Any]:
    captive = recorded_vector(results, "plant.pose")
    free = recorded_vector(results, "freeflight.pose")
    if captive is None or free is None:
        missing = [name for name, v in (("plant.pose", captive), ("freeflight.pose", free)) if v is None]
        return {"source": NOT_RECORDED, "missing": missing}
    rows = freeflight_rows(results, summary)
    time = results.time[rows]
    captive, free = captive[rows], free[rows]
    position = captive[:, :3] - free[:, :3]
    angles, rotation = attitude_difference(captive[:, 3:], free[:, 3:])
    pos_peaks = [_peak(position[:, i], time) for i in range(3)]
    att_peaks = [_peak(angles[:, i], time) for i in range(3)]
    distance = _peak(np.linalg.norm(position, axis=1), time)
    turn = _peak(rotation, time)
    every = len(rows) // max(int(rows.sum()), 1)
    return {
        "source": "plant.pose - freeflight.pose",
        "compared_rows": int(rows.sum()),
        "compared_at": "every recorded row" if rows.all() else f"free-flight communication points (every {every} rows)",
        "max_abs_position_m": {axis: _float(p[0]) for axis, p in zip(POSE_AXES[:3], pos_peaks)},
        "max_position_m": _float(distance[0]),
        "max_position_at_s": _float(distance[1]),
        "max_abs_attitude_deg": {axis: _float(p[0] * _DEG) for axis, p in zip(POSE_AXES[3:], att_peaks)},
        "max_attitude_deg": _float(turn[0] * _DEG),
        "max_attitude_at_s": _float(turn[1]),
        "final_position_m": _float(float(np.linalg.norm(position[-1])) if len(position) else math.nan),
    }


# -------------------------------------------------------------- actuators
def joint_effort(results, joint: int) -> tuple[np.ndarray | None, str]:
    """Effort series of a joint (N m; N for joint 3) and where it came from."""
    for name in (f"act{joint}.effort", f"plant.tau[{joint}]", f"controller.tau[{joint}]"):
        values = recorded_series(results, name)
        if values is not None:
            return values, name
    return None, NOT_RECORDED


def drive_effort(results, joint: int, effort: np.ndarray) -> tuple[np.ndarray | None, str, str]:
    """The effort in the space of Table 5.2: rod force (N) of a linear actuator, else the joint effort.

    Returns the series, its source and unit; the rod force is the recorded
    ``act<j>.rod_force`` or else converted (:func:`to_drive_space`).
    """
    if joint in LINEAR_ACTUATOR_JOINTS:
        rod = recorded_series(results, f"act{joint}.rod_force")
        if rod is not None and np.any(rod != 0.0):
            return rod, f"act{joint}.rod_force", "N"
    return to_drive_space(results, joint, effort)


def to_drive_space(results, joint: int, effort: np.ndarray) -> tuple[np.ndarray | None, str, str]:
    """Joint effort series converted to the drive's space (rod force, N, for joints 1, 2, 5).

    Returns the series (None when a needed ``plant.q`` is missing), how it
    was obtained, and its unit.
    """
    if joint not in LINEAR_ACTUATOR_JOINTS:
        return effort, "joint effort", "N" if joint == 3 else "N.m"
    q = recorded_series(results, f"plant.q[{joint}]")
    if q is None:
        return None, NOT_RECORDED, "N"
    geometry = mss_linear_actuator(joint)
    force = np.empty(len(effort))
    for i, (tau, angle) in enumerate(zip(effort, q)):
        try:
            force[i] = geometry.rod_force(float(tau), float(angle))
        except DeadCentreError:
            force[i] = math.nan
    return force, f"joint torque / moment arm (plant.q[{joint}])", "N"


def joint_power(results, joint: int, effort: np.ndarray | None) -> tuple[np.ndarray | None, str]:
    """Mechanical power series of a joint (W) and where it came from."""
    power = recorded_series(results, f"act{joint}.power")
    if power is not None:
        return power, f"act{joint}.power"
    rate = recorded_series(results, f"plant.qd[{joint}]")
    if effort is not None and rate is not None:
        return effort * rate, "effort * plant.qd"
    return None, NOT_RECORDED


def _actuator_metrics(results) -> dict[str, Any]:
    joints: dict[str, Any] = {}
    time = results.time
    for joint in range(1, 7):
        table_effort, table_power = TABLE_5_2[joint]
        entry: dict[str, Any] = {"table_5_2_effort": table_effort, "table_5_2_power_W": table_power,
                                 "rated_effort": joint_sizing(joint).effort_max}
        effort, source = joint_effort(results, joint)
        entry["effort_source"] = source
        if effort is None:
            entry.update(peak_effort=NOT_RECORDED, effort_ratio=NOT_RECORDED)
        else:
            drive, drive_source, unit = drive_effort(results, joint, effort)
            entry["effort_quantity"] = "rod force" if joint in LINEAR_ACTUATOR_JOINTS else "joint effort"
            entry["effort_unit"] = unit
            if drive is None:
                entry.update(peak_effort=NOT_RECORDED, effort_ratio=NOT_RECORDED, drive_source=drive_source)
            else:
                peak, at = _peak(drive, time)
                entry.update(peak_effort=_float(peak), peak_effort_at_s=_float(at), drive_source=drive_source,
                             effort_ratio=_float(peak / table_effort))
        power, power_source = joint_power(results, joint, effort)
        entry["power_source"] = power_source
        if power is None:
            entry.update(peak_power_W=NOT_RECORDED, power_ratio=NOT_RECORDED)
        else:
            peak, at = _peak(power, time)
            entry.update(peak_power_W=_float(peak), peak_power_at_s=_float(at), power_ratio=_float(peak / table_power))
        joints[str(joint)] = entry
    sources = {e["effort_source"].partition(".")[0] for e in joints.values()} - {NOT_RECORDED}
    return {"source": ", ".join(sorted(sources)) if sources else NOT_RECORDED,
            "power": "peak |P|, driving or braking", "joints": joints}


# ---------------------------------------------------------------- inertia
def _inertia_metrics(results) -> dict[str, Any] | str:
    moments = recorded_vector(results, "controller.store_inertia_est", 3)
    if moments is None or not len(moments):
        return NOT_RECORDED
    start, end = moments[0], moments[-1]
    return {"source": "controller.store_inertia_est",
            "start_kg_m2": [_float(float(x)) for x in start],
            "end_kg_m2": [_float(float(x)) for x in end],
            "end_over_start": [_float(float(b / a)) if a > 0.0 else None for a, b in zip(start, end)]}


# --------------------------------------------------------------- validity
def _ever(results, name: str) -> bool | str:
    values = recorded_series(results, name)
    return NOT_RECORDED if values is None else bool(np.any(values > 0.5))


def _minimum(values: np.ndarray | None) -> float | None | str:
    if values is None or not len(values):
        return NOT_RECORDED
    return _float(float(np.min(values)))


def _validity(results, summary) -> dict[str, Any]:
    flags: dict[str, Any] = {}
    flags["balance_overload"] = _ever(results, "balance.overload")
    saturation = {j: _ever(results, f"act{j}.saturated") for j in range(1, 7)}
    recorded = {j: s for j, s in saturation.items() if s != NOT_RECORDED}
    flags["saturated_joints"] = [j for j, s in recorded.items() if s] if recorded else NOT_RECORDED
    if len(recorded) not in (0, 6):
        flags["saturation_unrecorded_joints"] = [j for j in saturation if j not in recorded]
    inside = recorded_series(results, "plant.in_workspace")
    margin = recorded_series(results, "plant.margin_workspace")
    if inside is not None:
        flags["workspace_exit"] = bool(np.any(inside < 0.5))
    elif margin is not None:
        flags["workspace_exit"] = bool(np.any(margin < 0.0))
    else:
        flags["workspace_exit"] = NOT_RECORDED
    flags["workspace_margin_min_m"] = _minimum(margin)
    flags["joint_margin_min"] = _minimum(recorded_series(results, "plant.margin_joint"))

    reasons, unchecked = [], []
    status = (summary or {}).get("status")
    if status not in (None, "completed", "terminated"):
        reasons.append(f"run {status}")
    saturated, margin_min = flags["saturated_joints"], flags["joint_margin_min"]
    for key, bad in (("balance_overload", flags["balance_overload"] is True),
                     ("saturated_joints", isinstance(saturated, list) and bool(saturated)),
                     ("workspace_exit", flags["workspace_exit"] is True),
                     ("joint_margin_min", isinstance(margin_min, float) and margin_min < 0.0)):
        if flags[key] == NOT_RECORDED:
            unchecked.append(key)
        elif bad:
            reasons.append(key)
    flags["valid"] = not reasons
    flags["reasons"] = reasons
    flags["unchecked"] = unchecked
    return flags


# ------------------------------------------------------------------ entry
def thesis_case(summary: Mapping[str, Any] | None) -> int | None:
    """Thesis case number (1-3) named by the scenario (``case3-realistic`` -> 3), if any."""
    name = str((summary or {}).get("name", ""))
    match = re.match(r"case[\s_-]*([123])(?!\d)", name, flags=re.IGNORECASE)
    return int(match.group(1)) if match else None


def compute_metrics(results, summary: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The metrics of :func:`report`, without writing anything.

    Parameters
    ----------
    results : cosim.results.Results
        Recorded series (``.time`` in s, ``results["comp.var"]``).
    summary : mapping, optional
        The run summary (``summary.json`` content): its status and the
        components' steps are used.

    Returns
    -------
    dict
        JSON-serialisable metrics (module docstring).
    """
    time = np.asarray(results.time, dtype=float)
    metrics: dict[str, Any] = {
        "rows": int(len(time)),
        "duration_s": _float(float(time[-1] - time[0])) if len(time) else 0.0,
        "force_error": _force_metrics(results),
        "trajectory_error": _trajectory_metrics(results, summary),
        "actuators": _actuator_metrics(results),
        "store_inertia": _inertia_metrics(results),
        "validity": _validity(results, summary),
    }
    metrics["valid"] = metrics["validity"]["valid"]
    case = thesis_case(summary)
    if case is not None:
        thesis = dict(THESIS_CASES[case], case=case)
        force = metrics["force_error"].get("max_force_N")
        position = metrics["trajectory_error"].get("max_position_m")
        if isinstance(force, float):
            thesis["force_error_ratio"] = force / thesis["max_force_error_N"]
        if isinstance(position, float):
            thesis["position_error_ratio"] = position / thesis["max_position_error_m"]
        metrics["thesis"] = thesis
    return metrics


def report(results, summary: Mapping[str, Any] | None, out: str | Path, plots: bool = True) -> dict[str, Any]:
    """Metrics of an MSS run, and its Chapter V figures (the scenario ``results.report`` hook).

    Parameters
    ----------
    results : cosim.results.Results
        Recorded series.
    summary : mapping
        The run summary (``summary.json`` content).
    out : str or Path
        Result folder; figures go to ``out/plots``.
    plots : bool
        Draw the figures (PNG).

    Returns
    -------
    dict
        :func:`compute_metrics`, plus ``plots``: the figure files written
        (relative to ``out``).

    Examples
    --------
    In a scenario::

        results: {report: "components.mss.report:report"}
    """
    metrics = compute_metrics(results, summary)
    if plots:
        from .plots import plot_report

        out = Path(out)
        written = plot_report(results, summary, out / "plots")
        metrics["plots"] = [str(path.relative_to(out)) for path in written]
    return metrics
