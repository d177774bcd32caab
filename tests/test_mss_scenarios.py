"""The MSS and double-pendulum scenarios run end to end through the orchestrator.

Force error = true interface wrench minus desired (``plant.w_bal -
controller.w_des``, balance axes): the residual a free-flight simulation would
get wrong. Position error = distance of the store from the free-flight
reference (``freeflight.pose``), or from the analytic parabola of the
pendulum's object. The rows at t = 0 precede the first controller sample and
are left out.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cosim import load_scenario, simulate
from cosim.sweep import scenario_with

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def run(name: str, stop: float | None = None):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    results = replace(scenario.results, report=None)
    experiment = scenario.experiment if stop is None else replace(scenario.experiment, stop=stop)
    return simulate(replace(scenario, experiment=experiment, results=results))


def vectors(results, base: str, n: int) -> np.ndarray:
    return np.column_stack([results[f"{base}[{i}]"] for i in range(1, n + 1)])


def force_error(results, after: float = 0.0) -> np.ndarray:
    """Largest |plant.w_bal - controller.w_des| per axis over the rows after ``after``."""
    rows = results.time > after + 1e-9
    error = vectors(results, "plant.w_bal", 6) - vectors(results, "controller.w_des", 6)
    return np.abs(error[rows]).max(axis=0)


def position_error(results) -> np.ndarray:
    """Distance (m) of the store from the free-flight reference, per row."""
    return np.linalg.norm(vectors(results, "plant.pose", 3) - vectors(results, "freeflight.pose", 3), axis=1)


def test_case1_realistic_meets_the_thesis_figures_over_the_whole_fall():
    run_ = run("case1-realistic")
    assert run_.summary.status == "completed" and run_.summary.end_time == pytest.approx(0.5)
    r = run_.results
    assert force_error(r)[:3].max() <= 0.1  # N (thesis Section 5.3: about 0.1 N)
    assert force_error(r)[3:].max() <= 0.01  # N m
    z_error = np.abs(r["plant.pose[3]"] - r["freeflight.pose[3]"]).max()
    assert z_error <= 2e-3  # m (thesis: less than 2 mm)
    assert r["plant.pose[3]"][-1] == pytest.approx(2.0 - 0.5 * 9.81 * 0.25, abs=3e-3)


def test_case2_realistic_meets_the_force_and_position_targets_over_the_whole_run():
    run_ = run("case2-realistic")
    assert run_.summary.status == "completed"
    r = run_.results
    assert position_error(r).max() <= 0.015
    # Every 0.5 ms row, inside the controller samples too (demand ramps, tared store mass).
    assert force_error(r)[:3].max() <= 0.8  # N (thesis requirement)
    assert force_error(r)[3:].max() <= 0.8


def test_case3_realistic_follows_the_free_flight_within_15_mm_and_bounds_the_force_error():
    run_ = run("case3-realistic")
    assert run_.summary.status == "completed" and run_.summary.end_time == pytest.approx(0.12)
    r = run_.results
    assert position_error(r).max() <= 0.015
    # Store mass weighed by the tare and its inertia from the inertial tare, demand ramps under
    # the ramped load, PCHIP tables, the balance averaging 4 conversions per sample, the load
    # observed with the balance's modes and the averaging at 60 Hz, the link drag modelled, the
    # load predicted from the tables 10 % low: every force meets the 0.8 N target.
    force = force_error(r)
    assert force[:3].max() <= 0.6  # N (0.23, 0.44, 0.375)
    assert force[3:].max() <= 0.2  # N m (0.11; 2.6 with the believed inertia)


def test_case3_without_the_inertial_tare_identifies_the_inertia_within_the_first_sample():
    # The believed moments of inertia 10 % high: the first sample after release misses the
    # captive moment by 9 % (Fz 1.0 N) before any reading can tell; identified in flight from
    # then on, the rest of the run stays within the target.
    scenario = scenario_with(SCENARIOS / "case3-realistic.yaml", [("controller.store_inertia_model", [0.0, 0.0, 0.0]),
                                                                  ("controller.inertia_identification", 0.2)])
    r = simulate(replace(scenario, results=replace(scenario.results, report=None))).results
    assert force_error(r)[:3].max() == pytest.approx(1.0, abs=0.1)  # N, Fz in the first sample
    assert force_error(r, after=1e-3)[:3].max() <= 0.7  # N (0.58)
    assert force_error(r, after=4e-3)[3:].max() <= 0.3  # N m (0.22; 1.7 unidentified)
    true = np.array([0.005958059211, 0.289954602, 0.289954602])  # kg m2, the plant's 5 kg store
    identified = vectors(r, "controller.store_inertia_est", 3)[-1]
    np.testing.assert_allclose(identified[1:], true[1:], rtol=0.01)


def test_aero_module_and_free_flight_reference_share_the_table_interpolation():
    """The captive store and its free-flight reference must meet the same aerodynamics."""
    for path in sorted(SCENARIOS.glob("case*.yaml")):
        components = load_scenario(path).components
        kinds = {name: spec.parameters.get("interpolation", "linear") for name, spec in components.items()
                 if spec.fmu in ("aero", "freeflight")}
        assert len(set(kinds.values())) <= 1, (path.name, kinds)  # none in a wind-off tare


@pytest.mark.parametrize("case", [1, 3])
def test_thesis_law_sampled_with_ideal_components_diverges_within_a_few_samples(case):
    run_ = run(f"case{case}-thesis-ideal")
    assert run_.summary.status == "failed"
    assert run_.summary.end_time <= 0.005
    assert force_error(run_.results).max() > 1e3  # N: growing by orders of magnitude per sample


def test_pendulum_forced_motion_with_the_free_flight_law_moves_the_object_as_if_free():
    run_ = run("pendulum-forced-free-flight-law")
    assert run_.summary.status == "completed"
    r = run_.results
    t = r.time
    angle = r["pendulum.q[1]"] + r["pendulum.q[2]"]
    fx, fy = r["pendulum.w_sensor[1]"], r["pendulum.w_sensor[2]"]
    force = np.column_stack([np.cos(angle) * fx - np.sin(angle) * fy, np.sin(angle) * fx + np.cos(angle) * fy])
    released = t > 0.1 + 1e-9
    assert np.abs(force - vectors(r, "controller.w_des", 2))[released].max() <= 1.5  # N on a 3 kg object
    k = int(np.searchsorted(t, 0.1 - 1e-9))
    elapsed = np.clip(t - 0.1, 0.0, None)
    x_free = r["pendulum.pos[1]"][k] - 0.5 * 5.0 * elapsed ** 2  # -15 N on 3 kg
    y_free = r["pendulum.pos[2]"][k] - 0.5 * 9.81 * elapsed ** 2
    assert np.hypot(r["pendulum.pos[1]"] - x_free, r["pendulum.pos[2]"] - y_free).max() <= 0.01


def test_pendulum_free_fall_with_the_thesis_law_diverges_at_once():
    run_ = run("pendulum-free-fall", stop=0.05)
    assert run_.summary.status == "failed" and run_.summary.end_time <= 0.005


def test_inertial_tare_measures_the_moments_of_inertia_the_case3_scenario_takes():
    run_ = run("case3-inertia-tare")
    assert run_.summary.status == "completed"
    r = run_.results
    measured = vectors(r, "controller.store_inertia_est", 3)[-1]
    true = np.array([0.005958059211, 0.289954602, 0.289954602])  # kg m2, the plant's 5 kg store
    believed = 1.1 * true  # the 5.5 kg store the controller is given
    assert vectors(r, "controller.store_inertia_est", 3)[0] == pytest.approx(believed, rel=1e-6)
    np.testing.assert_allclose(measured[1:], true[1:], rtol=0.01)  # transverse: -0.39 %, -0.44 %
    np.testing.assert_allclose(measured[0], true[0], rtol=0.15)  # axial, through joint 6's stiction: -10 %
    # the test scenario takes what the tare measured (its header says how it was obtained)
    case3 = load_scenario(SCENARIOS / "case3-realistic.yaml").components["controller"].parameters
    np.testing.assert_allclose(case3["store_inertia_model"], measured, rtol=1e-6)
    # the store rocks in place: held against its weight, about a degree about each axis
    pose = vectors(r, "plant.pose", 6)
    assert np.ptp(pose[:, :3], axis=0).max() <= 0.05  # m
    assert np.ptp(pose[:, 3:], axis=0).max() <= np.radians(5.0)
