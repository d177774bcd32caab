"""Force-controller cores: Jacobian transpose mapping, PID, feedforward, free-flight law, models.

References are computed independently here: finite differences of the plant's
forward kinematics, virtual work through the plant's RNEA, hand-evaluated
difference equations, the actuator and plant cores themselves, and the
closed-form Jacobian of thesis Eq. 4.1.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from components.actuator.core import ActuatorCore, ActuatorParameters
from components.actuator.sizing import joint_sizing
from components.aero.core import AeroCore, FlowConditions
from components.common.rotations import unskew
from components.controller.actuator_model import ActuatorLagModel
from components.controller.captive import captive_estimates, weigh_with_tare
from components.controller.core import (
    TABLE_4_7, ForceController, FreeFlightLaw, FreeFlightSettings, ThesisForceLaw, WrenchProfile,
)
from components.controller.filters import (
    AlphaBetaTracker,
    CriticalLowPass,
    DiscretePid,
    PidGains,
)
from components.controller.link_drag import LinkDragModel
from components.controller.load_observer import BalanceLoadObserver
from components.balance.core import BalanceCore, BalanceParameters
from components.controller.mechanism import MssMechanism
from components.controller.stability import (
    free_flight_load_loop, thesis_continuous_poles, thesis_sampled_loop,
)
from components.pendulum.core import PendulumCore
from components.pendulum.mechanism import PendulumMechanism
from components.pendulum.model import PendulumModel
from components.plant.core import PlantCore
from components.plant.friction import NO_FRICTION, FrictionParameters
from components.plant.kinematics import forward_kinematics, inverse_kinematics
from components.plant.model import ArmModel
from components.plant.store import basic_finner_store

DEG = math.pi / 180.0
CASE3_POSE = (2.2, 2.0, 0.75, -20.0 * DEG, 30.0 * DEG, 0.0)
RNG = np.random.default_rng(2006)


@pytest.fixture(scope="module")
def arm() -> ArmModel:
    return ArmModel()


@pytest.fixture(scope="module")
def q3(arm) -> np.ndarray:
    return inverse_kinematics(arm, CASE3_POSE)


def poses_near_case3(arm: ArmModel, count: int) -> list[np.ndarray]:
    spread = np.array([0.3, 0.3, 0.3, 0.3, 0.15, 0.5])
    return [inverse_kinematics(arm, np.array(CASE3_POSE) + spread * RNG.uniform(-1, 1, 6)) for _ in range(count)]


def balance_jacobian_by_differences(arm: ArmModel, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Balance-frame twist per joint rate, in balance axes, from central differences of the FK."""
    _, rotation = forward_kinematics(arm, q)
    columns = []
    for i in range(6):
        step = np.zeros(6)
        step[i] = h
        p_plus, r_plus = forward_kinematics(arm, q + step)
        p_minus, r_minus = forward_kinematics(arm, q - step)
        linear = (p_plus - p_minus) / (2 * h)
        angular = unskew((r_plus - r_minus) @ rotation.T) / (2 * h)
        columns.append(np.concatenate([rotation.T @ linear, rotation.T @ angular]))
    return np.array(columns).T


# ---------------------------------------------------------------- mechanism
def test_mss_mechanism_jacobian_matches_finite_differences_of_the_plant_kinematics(arm):
    mech = MssMechanism(arm)
    for q in poses_near_case3(arm, 10):
        mech.update(q, np.zeros(6), np.zeros(6))
        np.testing.assert_allclose(mech.jacobian, balance_jacobian_by_differences(arm, q), atol=1e-7)


def test_jacobian_transpose_maps_a_balance_wrench_as_virtual_work_through_the_rnea(arm):
    """J^T w is the joint effort that a wrench w of the sting on the store costs (plant RNEA)."""
    mech = MssMechanism(arm)
    zero = np.zeros(6)
    for q in poses_near_case3(arm, 5):
        w = RNG.normal(size=6) * np.array([50, 50, 50, 5, 5, 5])
        mech.update(q, zero, zero)
        # a load -w on the store is what a sting pushing with w must react
        forces = arm.external_forces(q, -w, np.zeros(3), np.zeros(3))
        by_rnea = arm.rnea(q, zero, zero, forces) - arm.rnea(q, zero, zero)
        np.testing.assert_allclose(mech.jacobian.T @ w, by_rnea, atol=1e-9)


def test_thesis_law_joint_error_is_the_jacobian_transpose_of_the_force_error(arm, q3):
    law = ThesisForceLaw(MssMechanism(arm), TABLE_4_7, 1e-3)
    w_des = np.array([0.0, 0.0, 49.05, 0.0, 0.0, 0.0])
    w = np.array([1.0, -2.0, 45.0, 0.1, -0.3, 0.2])
    law.step(q3, np.zeros(6), w, w_des, True)
    np.testing.assert_allclose(law.joint_error, balance_jacobian_by_differences(arm, q3).T @ (w_des - w), atol=1e-6)


def test_inertial_wrench_and_free_acceleration_are_inverse_and_match_the_plant_balance_wrench(arm, q3):
    mech = MssMechanism(arm)
    qd, qdd = RNG.normal(size=6), RNG.normal(size=6) * 5
    plant = PlantCore(arm, friction=NO_FRICTION)
    tau = arm.rnea(q3, qd, qdd)  # no load on the store: the plant accelerates by qdd
    plant.set_inputs(tau, np.zeros(6), np.zeros(3), np.zeros(3))
    plant.reset(q3, qd)
    mech.update(q3, qd, plant.a)
    np.testing.assert_allclose(plant.a, qdd, atol=1e-9)
    np.testing.assert_allclose(mech.inertial_wrench(), plant.balance_wrench, atol=1e-9)
    np.testing.assert_allclose(mech.free_acceleration(mech.inertial_wrench()), mech.acceleration, atol=1e-9)


def test_pendulum_jacobian_in_end_effector_axes_is_eq_4_1():
    pendulum = PendulumModel()
    mech = PendulumMechanism(pendulum)
    l1, l2 = pendulum.parameters.link1.length, pendulum.parameters.link2.length
    for q in RNG.uniform(-3, 3, (10, 2)):
        mech.update(q, np.zeros(2), np.zeros(2))
        angle = q[0] + q[1]
        to_local = np.array([[math.cos(angle), math.sin(angle)], [-math.sin(angle), math.cos(angle)]])
        eq_4_1 = np.array([[l1 * math.sin(q[1]), l2 + l1 * math.cos(q[1])], [0.0, l2]])  # J^T
        np.testing.assert_allclose((to_local @ mech.jacobian).T, eq_4_1, atol=1e-12)
        # a sensor reading in end-effector axes turns into earth axes
        np.testing.assert_allclose(to_local @ mech.to_task(q, np.array([3.0, -4.0])), [3.0, -4.0], atol=1e-12)


def test_pendulum_sensor_reads_the_weight_when_held_and_nothing_in_free_fall():
    pendulum = PendulumModel()
    core = PendulumCore(pendulum)
    q = np.array([60.0 * DEG, -40.0 * DEG])
    mech = PendulumMechanism(pendulum)
    core.set_inputs(pendulum.rnea(q, np.zeros(2), np.zeros(2)))
    core.reset(q)
    np.testing.assert_allclose(mech.to_task(q, core.sensor), [0.0, 3.0 * 9.81], atol=1e-9)
    mech.update(q, np.zeros(2), np.zeros(2))
    qdd = np.linalg.solve(mech.jacobian, np.array([0.0, -9.81]))  # the object falls, at rest now
    core.set_inputs(pendulum.rnea(q, np.zeros(2), qdd, np.zeros(2)))
    core.reset(q)
    np.testing.assert_allclose(core.sensor[:2], 0.0, atol=1e-9)


# ---------------------------------------------------------------- PID
def test_discrete_pid_is_backward_euler_integral_and_backward_difference_without_kick():
    pid = DiscretePid(PidGains((2.0,), (10.0,), (0.5,)), 0.01)
    errors = [1.0, 1.0, 3.0, -1.0]
    outputs = [float(pid.step(np.array([e]))[0]) for e in errors]
    integral, previous, expected = 0.0, None, []
    for e in errors:
        integral += 10.0 * 0.01 * e
        derivative = 0.0 if previous is None else 0.5 * (e - previous) / 0.01
        expected.append(2.0 * e + integral + derivative)
        previous = e
    np.testing.assert_allclose(outputs, expected, rtol=1e-12)
    assert outputs == pytest.approx([2.1, 2.2, 106.5, -201.6])


def test_pid_derivative_filter_is_a_first_order_lag_of_the_raw_derivative():
    pid = DiscretePid(PidGains((0.0,), (0.0,), (1.0,)), 0.01, derivative_time=0.04)
    pid.step(np.array([0.0]))
    out = [float(pid.step(np.array([0.01 * (k + 1)]))[0]) for k in range(30)]  # unit ramp: raw derivative 1
    weight = 0.01 / 0.05
    np.testing.assert_allclose(out, [1.0 - (1.0 - weight) ** (k + 1) for k in range(30)], rtol=1e-12)


def test_thesis_feedforward_is_the_rnea_of_gravity_and_velocity_terms_with_differentiated_positions(arm, q3):
    believed = arm.with_store(arm.store.scaled_mass(1.1))
    zero_gains = PidGains((0.0,) * 6, (0.0,) * 6, (0.0,) * 6)
    law = ThesisForceLaw(MssMechanism(believed), zero_gains, 1e-3)
    w = np.zeros(6)
    first = law.step(q3, np.full(6, 9.0), w, w, True)  # measured rates are not used
    np.testing.assert_allclose(first, believed.rnea(q3, np.zeros(6), np.zeros(6)), atol=1e-9)
    q_next = q3 + 1e-3 * np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])
    second = law.step(q_next, np.zeros(6), w, w, True)
    np.testing.assert_allclose(second, believed.rnea(q_next, (q_next - q3) / 1e-3, np.zeros(6)), atol=1e-9)
    without = ThesisForceLaw(MssMechanism(believed), zero_gains, 1e-3, computed_torque=False)
    np.testing.assert_allclose(without.step(q3, np.zeros(6), w, w, True), 0.0)


# ---------------------------------------------------------------- free-flight law
def test_free_flight_law_makes_the_plant_balance_read_the_desired_wrench_at_once(arm, q3):
    """Exact model, exact load, ideal actuators: the plant's wrench right after the demand is w_des."""
    qd = RNG.normal(size=6)
    aero = AeroCore(flow=FlowConditions(mach=0.2))
    load = aero.compute(arm.frame_placement(q3).rotation, np.zeros(3)).wrench.copy()
    w_des = np.array([0.0, 0.0, 5.0, 0.0, 0.2, 0.0])
    law = FreeFlightLaw(MssMechanism(arm), FreeFlightSettings(initial_load=tuple(load), midpoint=False), 1e-3)
    demand = law.step(q3, qd, np.zeros(6), w_des, True)
    plant = PlantCore(arm, friction=NO_FRICTION)
    plant.set_inputs(demand, load, np.zeros(3), np.zeros(3))
    plant.reset(q3, qd)
    np.testing.assert_allclose(plant.balance_wrench, w_des, atol=1e-8)


def test_disturbance_observer_input_does_not_depend_on_the_believed_store_mass(arm, q3):
    q, qd, qdd = q3, RNG.normal(size=6), RNG.normal(size=6)
    w = np.array([3.0, -1.0, 40.0, 0.2, 1.0, -0.5])
    efforts = []
    for factor in (1.0, 1.1, 0.7):
        mech = MssMechanism(arm.with_store(arm.store.scaled_mass(factor)))
        mech.update(q, qd, qdd)
        efforts.append(mech.inverse_dynamics(q, qd, qdd, mech.inertial_wrench() - w))
    np.testing.assert_allclose(efforts[1], efforts[0], atol=1e-8)
    np.testing.assert_allclose(efforts[2], efforts[0], atol=1e-8)


def test_free_flight_law_in_a_sampled_loop_keeps_a_falling_store_free_with_a_wrong_mass():
    """Wind off, 10 % mass error, no friction: a 5 kg store falls at g for 50 ms with < 1 mN of interface force."""
    store = basic_finner_store(5.0)
    arm = ArmModel(store, base_position=(2.2, 0.0, 0.8))
    plant = PlantCore(arm, friction=NO_FRICTION)
    plant.set_pose((2.2, 1.5, 2.0, 0.0, 0.0, 0.0))
    mech = MssMechanism(arm.with_store(store.scaled_mass(1.1)))
    controller = ForceController(mech, FreeFlightLaw(mech, FreeFlightSettings(), 1e-3), WrenchProfile())
    z0, worst = plant.pose[2], 0.0
    for _ in range(50):
        demand = controller.step(0.0, plant.q.copy(), plant.v.copy(), plant.balance_wrench.copy(), np.zeros(6))
        plant.step(1e-3, demand.copy())
        worst = max(worst, float(np.abs(plant.balance_wrench - controller.w_des).max()))
    assert worst < 1e-3
    assert plant.pose[2] - z0 == pytest.approx(-0.5 * 9.81 * 0.05 ** 2, abs=1e-6)


def test_wrench_profile_holds_the_weight_before_release_and_adds_the_ejector_pulse():
    profile = WrenchProfile(release_time=0.1, ejector_force=200.0, ejector_start=0.1, ejector_duration=0.02)
    hold, external = np.array([0.0, 0.0, 49.0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(profile.desired(0.05, hold, external), [1.0, 0, 49.0, 0, 0, 0])
    np.testing.assert_allclose(profile.desired(0.1, hold, external), [1.0, 0, 200.0, 0, 0, 0])
    np.testing.assert_allclose(profile.desired(0.119, hold, external), [1.0, 0, 200.0, 0, 0, 0])
    np.testing.assert_allclose(profile.desired(0.12, hold, external), [1.0, 0, 0, 0, 0, 0])
    assert not profile.released(0.0999) and profile.released(0.1)


def test_wrench_profile_rocks_the_store_with_cosine_moments_from_the_release_on():
    profile = WrenchProfile(release_time=0.1, excitation_moment=(0.2, 3.0, 0.0), excitation_hz=(6.0, 4.0, 5.0))
    hold, external = np.array([0.0, 0.0, 49.0, 0, 0, 0]), np.array([0.0, 0, 49.0, 0, 0, 0])
    np.testing.assert_allclose(profile.desired(0.05, hold, external), [0, 0, 98.0, 0, 0, 0])
    np.testing.assert_allclose(profile.desired(0.1, hold, external), [0, 0, 49.0, 0.2, 3.0, 0.0])
    t = 0.1 + 0.03
    expected = [0.2 * math.cos(2 * math.pi * 6.0 * 0.03), 3.0 * math.cos(2 * math.pi * 4.0 * 0.03), 0.0]
    np.testing.assert_allclose(profile.desired(t, hold, external)[3:], expected, atol=1e-12)
    with pytest.raises(ValueError, match="excitation_hz must be positive"):
        WrenchProfile(excitation_moment=(0.0, 1.0, 0.0), excitation_hz=(1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="as many values"):
        WrenchProfile(excitation_moment=(1.0,), excitation_hz=(1.0, 2.0))


def test_friction_compensation_of_a_joint_leaving_rest_opposes_the_motion_from_the_first_instant(arm, q3):
    """At rest, the ramp's start effort carries the kinetic friction against the acceleration to come."""
    aero = AeroCore(flow=FlowConditions(mach=0.2))
    load = aero.compute(arm.frame_placement(q3).rotation, np.zeros(3)).wrench.copy()
    friction = FrictionParameters((16.0, 5.0, 6.5, 3.0, 1.35, 0.08), (24.0, 7.5, 9.75, 4.5, 2.0, 0.12),
                                  (16.0, 5.0, 6.5, 3.0, 1.35, 0.08), 1e-5)
    demands = []
    laws = []
    for model in (friction, None):
        settings = FreeFlightSettings(initial_load=tuple(load), friction=model, drive_substeps=2)
        law = FreeFlightLaw(MssMechanism(arm), settings, 1e-3)
        demands.append(law.step(q3, np.zeros(6), -load - MssMechanism(arm).weight_wrench(q3), np.zeros(6), True))
        laws.append(law)
    # the start effort (ideal drives: the demand) carries the kinetic friction along the rate half
    # a drive step on (0.25 ms), nearly all of it here; with the direction of qd = 0 it carried none
    heading = laws[0].qdd_ref * 2.5e-4
    expected = np.array(friction.kinetic) * np.tanh(heading / 1e-3)
    assert (np.abs(expected) > 0.99 * np.array(friction.kinetic)).all()
    np.testing.assert_allclose(demands[0] - demands[1], expected, rtol=1e-9)


@pytest.mark.parametrize("variant", ["tracker", "observer and link drag", "observer of an averaging balance"])
def test_controller_state_round_trip_replays_bit_for_bit(arm, q3, variant):
    mech = MssMechanism(arm)
    settings = FreeFlightSettings()
    if variant != "tracker":
        settings = FreeFlightSettings(drive_substeps=2)
    extras = {}
    if variant == "observer and link drag":
        extras = dict(load_observer=BalanceLoadObserver(BalanceParameters.default(), 1e-3, 2, 50.0),
                      disturbance_model=LinkDragModel(ArmModel(), 0.2))
    if variant == "observer of an averaging balance":
        averaging = BalanceParameters.default(reading_period=2.5e-4, average_over=1e-3)
        extras = dict(load_observer=BalanceLoadObserver(averaging, 1e-3, 2, 50.0))
    controller = ForceController(mech, FreeFlightLaw(mech, settings, 1e-3, **extras), WrenchProfile())
    inputs = [(q3 + 1e-4 * k, np.full(6, 0.01 * k), np.full(6, 0.1 * k)) for k in range(6)]
    for q, qd, w in inputs[:3]:
        controller.step(0.0, q, qd, w, np.zeros(6))
    saved = controller.get_state()
    first = [controller.step(0.0, q, qd, w, np.zeros(6)).copy() for q, qd, w in inputs[3:]]
    controller.set_state(saved)
    second = [controller.step(0.0, q, qd, w, np.zeros(6)).copy() for q, qd, w in inputs[3:]]
    np.testing.assert_array_equal(first, second)


# ---------------------------------------------------------------- filters and models
def test_alpha_beta_tracker_follows_a_ramp_without_lag_and_its_errors_decay_with_theta():
    dt, bandwidth = 1e-3, 20.0
    tracker = AlphaBetaTracker(1, dt, bandwidth)
    errors = []
    for k in range(400):
        tracker.update(np.array([3.0 + 50.0 * k * dt]))
        errors.append(abs(tracker.predict(1.0)[0] - (3.0 + 50.0 * (k + 1) * dt)))
    theta = math.exp(-2.0 * math.pi * bandwidth * dt)
    assert errors[-1] < 1e-9
    assert errors[200] < 50.0 * 200 * theta ** 200  # double pole at theta: k theta^k envelope


def test_link_drag_model_gives_the_captive_link_drag_efforts_and_follows_the_pose(arm):
    model = LinkDragModel(ArmModel(), 0.2)
    q = inverse_kinematics(arm, CASE3_POSE)
    captive = captive_estimates(CASE3_POSE, 0.2, 5.0, 5.0)  # RNEA with and without the drag forces
    np.testing.assert_allclose(model.efforts(q), captive.joint_disturbance, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(LinkDragModel(ArmModel(), 0.2, 0.8).efforts(q), 0.8 * model.efforts(q), rtol=1e-12)
    moved = inverse_kinematics(arm, (2.0, 1.8, 0.9, 10.0 * DEG, -2.0 * DEG, 0.0))
    np.testing.assert_allclose(model.efforts(moved), captive_estimates(
        (2.0, 1.8, 0.9, 10.0 * DEG, -2.0 * DEG, 0.0), 0.2, 5.0, 5.0).joint_disturbance, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(LinkDragModel(ArmModel(), 0.0).efforts(q), np.zeros(6))


def test_disturbance_model_is_compensated_and_the_observer_starts_net_of_it(arm, q3):
    """With the link drag as a model, the first demands are those of the observer started on it."""
    drag = LinkDragModel(ArmModel(), 0.2)
    tau_drag = drag.efforts(q3)
    mech = lambda: MssMechanism(ArmModel())  # noqa: E731
    observed = FreeFlightLaw(mech(), FreeFlightSettings(initial_disturbance=tuple(tau_drag)), 1e-3)
    modelled = FreeFlightLaw(mech(), FreeFlightSettings(initial_disturbance=tuple(tau_drag)), 1e-3,
                             disturbance_model=drag)
    zero = np.zeros(6)
    np.testing.assert_allclose(modelled.step(q3, zero, zero, zero, True), observed.step(q3, zero, zero, zero, True),
                               rtol=1e-5)  # the model follows the half sample's motion
    np.testing.assert_allclose(modelled.disturbance, 0.0, atol=1e-9)


@pytest.mark.parametrize("order", [2, 3])
def test_balance_load_observer_is_stable(order):
    for bandwidth in (20.0, 50.0, 100.0):
        observer = BalanceLoadObserver(BalanceParameters.default(), 1e-3, 2, bandwidth, order)
        closed = (np.eye(observer.state.size) - observer.gain @ observer._c) @ observer._f
        assert max(abs(np.linalg.eigvals(closed))) < 1.0


def test_balance_load_observer_reads_the_balance_ringing_as_ringing_not_as_load():
    """A load ramp whose rate reverses at 50 ms, read through the (noise-free) default balance:
    100 ms later the moment modes (39-43 Hz, 5 % damping) still ring; the tracker fed the
    reading minus the model's response to the inertial wrench (zero here) takes the ringing for
    load, the observer, which carries the bridges' states, follows the ramp."""
    params = BalanceParameters.default()
    balance = BalanceCore(params.replace(noise_std=np.zeros(6), lsb=np.zeros(6)))
    rate = np.array([-0.5, 1.0, 2.0, 0.05, 0.8, -0.6]) * 1e3  # N/s, N m/s
    load = lambda t: np.array([5.0, -3.0, 10.0, 0.2, -1.0, 0.5]) + rate * (min(t, 0.05) - 0.5 * max(t - 0.05, 0.0))  # noqa: E731
    balance.reset(-load(0.0))
    observer = BalanceLoadObserver(params, 1e-3, 2, 30.0)
    observer.reset(balance.measured.copy(), load(0.0))
    tracker = AlphaBetaTracker(6, 1e-3, 30.0)
    tracker.reset(load(0.0))
    for k in range(1, 151):
        for i in (1, 2):  # the balance steps with the drives, each step holding its end value
            balance.step(0.5e-3, -load((k - 1 + 0.5 * i) * 1e-3))  # sting on store: -load, store at rest
        observer.update(np.zeros(6), balance.measured)
        tracker.update(-balance.measured)
    observed, tracked = np.abs(observer.level - load(0.15)), np.abs(tracker.level - load(0.15))
    assert observed.max() < 0.06  # N, N m
    assert np.all(tracked[4:] > 0.3) and np.all(observed[4:] < 0.15 * tracked[4:])  # My, Mz


def test_balance_load_observer_of_an_averaging_balance_models_the_mean_and_is_stable():
    """The balance reads the mean of 8 conversions over the 1 ms sample (half a sample late on a
    ramp): the observer that models the averaging follows the kinked ramp of the test above, one
    that takes the mean for the reading at the sample's end lags by the load rate times ~0.44 ms."""
    params = BalanceParameters.default(reading_period=1.25e-4, average_over=1e-3)
    balance = BalanceCore(params.replace(noise_std=np.zeros(6), lsb=np.zeros(6)))
    rate = np.array([-0.5, 1.0, 2.0, 0.05, 0.8, -0.6]) * 1e3
    load = lambda t: np.array([5.0, -3.0, 10.0, 0.2, -1.0, 0.5]) + rate * (min(t, 0.05) - 0.5 * max(t - 0.05, 0.0))  # noqa: E731
    balance.reset(-load(0.0))
    aware = BalanceLoadObserver(params, 1e-3, 2, 30.0)
    unaware = BalanceLoadObserver(BalanceParameters.default(), 1e-3, 2, 30.0)
    for observer in (aware, unaware):
        observer.reset(balance.measured.copy(), load(0.0))
        closed = (np.eye(observer.state.size) - observer.gain @ observer._c) @ observer._f
        assert max(abs(np.linalg.eigvals(closed))) < 1.0
    for k in range(1, 151):
        for i in (1, 2):
            balance.step(0.5e-3, -load((k - 1 + 0.5 * i) * 1e-3))
        for observer in (aware, unaware):
            observer.update(np.zeros(6), balance.measured)
    aware_error, unaware_error = np.abs(aware.level - load(0.15)), np.abs(unaware.level - load(0.15))
    assert aware_error.max() < 0.06
    np.testing.assert_allclose(unaware_error[:3], 0.5 * np.abs(rate[:3]) * 0.4375e-3, rtol=0.2)
    # the averaged reading's noise: 1/sqrt(8) of a conversion's
    np.testing.assert_allclose(np.sqrt(np.diag(aware._noise_covariance)), params.noise_std / math.sqrt(8.0))


def test_critical_low_pass_has_unit_gain_and_holds_masked_channels():
    lp = CriticalLowPass(2, 1e-3, 10.0)
    for _ in range(2000):
        lp.update(np.array([2.0, 5.0]), mask=np.array([True, False]))
    np.testing.assert_allclose(lp.output, [2.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("joint", range(1, 7))
def test_dead_beat_lag_inversion_makes_the_actuator_deliver_the_target_in_one_step(joint):
    sizing = joint_sizing(joint)
    actuator = ActuatorCore(ActuatorParameters.for_joint(joint, effort_max=1e9, rate_max=1e15, power_max=1e15))
    q = np.full(6, 0.5 * (sizing.stroke_min + sizing.stroke_max)) if sizing.geometry is None else np.zeros(6)
    if sizing.geometry is not None:
        q[joint - 1] = sizing.geometry.joint_angle(0.5 * (sizing.stroke_min + sizing.stroke_max), -math.pi, math.pi)
    model = ActuatorLagModel([joint_sizing(j).bandwidth_hz for j in range(1, 7)], 1e-3,
                             [joint_sizing(j).geometry for j in range(1, 7)])
    actuator.settle(10.0, q[joint - 1])
    model.reset(np.full(6, 10.0), q)
    for target in (40.0, -25.0, -25.0, 3.0):
        demand = model.demand_for(np.full(6, target), q)
        delivered = actuator.step(1e-3, demand[joint - 1], q[joint - 1], 0.0)
        assert delivered == pytest.approx(target, abs=1e-9)
        assert model.advance(demand, q)[joint - 1] == pytest.approx(delivered, abs=1e-9)


def test_captive_estimates_subtract_the_believed_weight_and_give_the_link_drag_efforts():
    wind_off = captive_estimates(CASE3_POSE, 0.0, 5.0, 5.5)
    arm = ArmModel()
    rotation = arm.frame_placement(inverse_kinematics(arm, CASE3_POSE)).rotation
    weight_in_balance_axes = rotation.T @ np.array([0.0, 0.0, -9.81])
    np.testing.assert_allclose(wind_off.balance_reading[:3], -5.0 * weight_in_balance_axes, atol=1e-9)
    np.testing.assert_allclose(wind_off.aero_load[:3], -0.5 * weight_in_balance_axes, atol=1e-9)  # mass error only
    np.testing.assert_allclose(wind_off.joint_disturbance, 0.0, atol=1e-9)
    wind_on = captive_estimates(CASE3_POSE, 0.2, 5.0, 5.0)
    aero = AeroCore(flow=FlowConditions(mach=0.2)).compute(rotation, np.zeros(3)).wrench
    np.testing.assert_allclose(wind_on.aero_load, aero, atol=1e-9)
    assert wind_on.joint_disturbance[0] < -1000.0  # column drag on joint 1 (N m)


# ---------------------------------------------------------------- stability
def test_sampled_thesis_law_diverges_and_the_continuous_one_is_stable(arm, q3):
    jac = arm.jacobian(q3, "balance", "local")
    sensitivity = arm.store_inertia().matrix() @ jac @ np.linalg.inv(arm.mass_matrix(q3))
    radius = max(abs(np.linalg.eigvals(thesis_sampled_loop(sensitivity, jac, TABLE_4_7, 1e-3))))
    assert radius > 1e5  # the derivative gain over one sample dominates
    proportional_only = PidGains(TABLE_4_7.kp, (0.0,) * 6, (0.0,) * 6)
    assert max(abs(np.linalg.eigvals(thesis_sampled_loop(sensitivity, jac, proportional_only, 1e-3)))) > 100.0
    assert thesis_continuous_poles(sensitivity, jac, TABLE_4_7).real.max() < 0.0


def test_free_flight_load_loop_is_stable_with_the_balance_model_and_not_without():
    wn_pitch = 267.46  # default balance, My channel (rad/s)
    for ratio in (1 / 1.1, 1.0, 1 / 1.5):
        assert free_flight_load_loop(1e-3, 50.0, ratio, wn_pitch).spectral_radius < 1.0
    assert free_flight_load_loop(1e-3, 50.0, 1 / 1.1, wn_pitch, balance_model=False).spectral_radius > 1.0
    ideal = free_flight_load_loop(1e-3, 50.0, 1 / 1.1, None)
    assert ideal.spectral_radius < 0.8 and ideal.peak_gain < 0.15


def test_tare_weighs_the_store_and_corrects_the_initial_load_to_the_true_mass():
    """A 10 % heavy belief, corrected by the wind-off tare, gives the true-mass captive estimate."""
    case = dict(pose=(2.2, 2.0, 0.75, -20 * DEG, 30 * DEG, 0.0), mach=0.2, store_mass=5.0)
    believed = captive_estimates(believed_mass=5.5, **case)
    exact = captive_estimates(believed_mass=5.0, **case)
    mass, load = weigh_with_tare(believed.aero_load, believed.tare, 5.5)
    assert mass == pytest.approx(5.0, rel=1e-12)
    np.testing.assert_allclose(load, exact.aero_load, atol=1e-9)
    assert np.linalg.norm(np.subtract(believed.aero_load, exact.aero_load)[:3]) == pytest.approx(4.905, abs=1e-3)


@pytest.mark.parametrize("joint", [1, 4])
def test_ramp_demand_makes_the_lagged_drive_meet_the_effort_ramp_in_every_drive_step(joint):
    """Two drive steps per sample, demand sampled at their middle: the actuator core's
    effort equals the needed ramp at the middle of each drive step, from any drive state."""
    sizing = joint_sizing(joint)
    dt, q = 1e-3, (72.5 * DEG if joint != 3 else 0.75)
    model = ActuatorLagModel((sizing.bandwidth_hz,), dt, (sizing.geometry,), substeps=2)
    core = ActuatorCore(replace_limits(ActuatorParameters.for_joint(joint)))
    core.settle(40.0, q, 0.0)
    model.reset(np.array([core.delivered]), np.array([q]))
    for start, slope in ((55.0, 2.0e4), (250.0, -3.0e4), (-80.0, 0.0)):
        demand, rate = model.ramp_demand_for(np.array([start]), np.array([slope]), np.array([q]))
        mean = model.advance_ramp(demand, rate, np.array([q]))
        efforts = [core.step(dt / 2, float(demand[0] + rate[0] * mid), q, 0.0) for mid in (0.25 * dt, 0.75 * dt)]
        np.testing.assert_allclose(efforts, [start + slope * 0.25 * dt, start + slope * 0.75 * dt], rtol=1e-9)
        assert mean[0] == pytest.approx(np.mean(efforts), rel=1e-9)


@pytest.mark.parametrize("joint", [1, 2, 5])
def test_ramp_demand_follows_the_moment_arm_of_a_moving_rod_drive(joint):
    """A rod drive takes its moment arm where each drive step starts: with the planned motion
    the actuator core's effort meets the ramp in both drive steps; with the arm held at the
    sample's start the second drive step misses it by the lagged rod force times the arm's change."""
    sizing = joint_sizing(joint)
    dt, q0, qd, qdd = 1e-3, 72.5 * DEG, 3.0, 400.0
    starts = [q0 + qd * s + 0.5 * qdd * s * s for s in (0.0, 0.5 * dt)]
    needs = [4.0e4 + 2.0e6 * mid for mid in (0.25 * dt, 0.75 * dt)]
    delivered = {}
    for planned in (True, False):
        model = ActuatorLagModel((sizing.bandwidth_hz,), dt, (sizing.geometry,), substeps=2)
        core = ActuatorCore(replace_limits(ActuatorParameters.for_joint(joint)))
        core.settle(3.0e4, q0, qd)
        model.reset(np.array([core.delivered]), np.array([q0]))
        motion = (np.array([qd]), np.array([qdd])) if planned else (None, None)
        demand, rate = model.ramp_demand_for(np.array([4.0e4]), np.array([2.0e6]), np.array([q0]), 1.0, *motion)
        mean = model.advance_ramp(demand, rate, np.array([q0]), *motion)
        delivered[planned] = [core.step(dt / 2, float(demand[0] + rate[0] * mid), q, qd)
                              for mid, q in zip((0.25 * dt, 0.75 * dt), starts)]
        if planned:
            assert mean[0] == pytest.approx(np.mean(delivered[planned]), rel=1e-9)
    np.testing.assert_allclose(delivered[True], needs, rtol=1e-9)
    arm0, arm1 = (sizing.geometry.moment_arm(q) for q in starts)
    held_error = delivered[False][1] - needs[1]
    # the lagged part of the first step's rod force, needs[0] / arm0, acts through arm1
    decay = math.exp(-2.0 * math.pi * sizing.bandwidth_hz * dt / 2)
    assert held_error == pytest.approx(decay * needs[0] / arm0 * (arm1 - arm0), rel=1e-6)
    assert abs(held_error) > 1.0


def replace_limits(params: ActuatorParameters) -> ActuatorParameters:
    """The drive without effort, rate, power and stroke limits (pure lag)."""
    return replace(params, effort_max=1e9, rate_max=1e15, power_max=1e12, stroke_min=-1e3, stroke_max=1e3)


def _case3_release(settings: FreeFlightSettings, steps: int = 40) -> float:
    """Case 3 release with the exact store, no friction, ideal drives and balance: largest
    force error (N) of the plant at the end of each drive step."""
    store = basic_finner_store(5.0)
    arm = ArmModel(store, base_position=(2.2, 0.0, 0.0))
    n = settings.drive_substeps
    plant = PlantCore(arm, friction=NO_FRICTION, substep=1e-3 / n)
    pose = (2.2, 2.0, 0.75, -20 * DEG, 30 * DEG, 0.0)
    plant.set_pose(pose)
    aero = AeroCore(flow=FlowConditions(mach=0.2))
    captive = captive_estimates(pose, 0.2, 5.0, 5.0)
    law = FreeFlightLaw(MssMechanism(arm), replace(settings, initial_load=captive.aero_load), 1e-3)
    controller = ForceController(law.mechanism, law, WrenchProfile())
    load = aero.compute(arm.frame_placement(plant.q).rotation, np.zeros(3)).wrench.copy()
    worst = 0.0
    for k in range(steps):
        demand = controller.step(k * 1e-3, plant.q.copy(), plant.v.copy(), plant.balance_wrench.copy(), np.zeros(6))
        demand = demand.copy()
        for i in range(n):
            plant.step(1e-3 / n, demand + law.demand_rate * (i + 0.5) * 1e-3 / n, load)
            worst = max(worst, float(np.abs(plant.balance_wrench - controller.w_des)[:3].max()))
            # The aerodynamics step with the plant, as the scenarios wire them.
            load = aero.compute(arm.frame_placement(plant.q).rotation, plant.velocity[:3]).wrench.copy()
    return worst


def test_demand_ramps_and_the_extrapolated_acceleration_remove_the_sample_hold_error():
    """Case 3 moves the arm at up to 7 rad/s: efforts held for 1 ms and the reading paired
    with the mean acceleration of the sample leave about 3 N within 40 ms; ramps on two drive
    steps and the acceleration extrapolated to the reading's instant leave a tenth of that."""
    held = _case3_release(FreeFlightSettings())
    ramped = _case3_release(FreeFlightSettings(drive_substeps=2, extrapolate_acceleration=True))
    assert held > 2.5
    assert ramped < 0.5


def test_demand_ramps_follow_the_load_change_within_the_sample():
    """Over the whole Case 3 run the store turns at up to 10 rad/s and its load changes in balance
    axes at up to 3 N/ms: with one load held over each sample's ramp the plant's wrench is off by a
    steady 2.1 N on Fz (1.8 N on Fy) late in the run; the load ramped with the tracker's rate, at
    the age of the load the plant holds, leaves about half of that (the tracker's lag where the
    load's rate jumps at the nodes of the aerodynamic tables)."""
    ramped = _case3_release(FreeFlightSettings(drive_substeps=2, extrapolate_acceleration=True), steps=120)
    assert ramped < 1.2
