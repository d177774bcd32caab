"""Identification of the store's rotational inertia beside the balance load observer.

References are independent of the module: the inertial wrenches ``I a + v x* I v``
of Pinocchio inertias, a noise-free balance core reading the wrench of a "true"
store while the observer is fed that of a believed store 10 % high, and an
``MssMechanism`` built afresh on an arm whose store has the new inertia.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from components.balance.core import BalanceCore, BalanceParameters
from components.controller.inertia_identification import inertia_regressor
from components.controller.load_observer import BalanceLoadObserver
from components.controller.mechanism import MssMechanism
from components.plant.kinematics import inverse_kinematics
from components.plant.model import ArmModel
from components.plant.store import basic_finner_store

DT = 1e-3  # controller sample (s)
SUBSTEPS = 2  # balance (drive) steps per sample
BANDWIDTH_HZ = 60.0
STORE_MASS = 5.0  # kg
TRUE_MOMENTS = np.array([0.006, 0.29, 0.26])  # kg m2, principal, about the centre of mass (y, z unequal: a swap shows)
BELIEVED_MOMENTS = 1.1 * TRUE_MOMENTS
INERTIA_ERROR = BELIEVED_MOMENTS - TRUE_MOMENTS  # what the identifier should find
AVERAGING = dict(reading_period=2.5e-4, average_over=1e-3)  # 4 conversions per 1 ms output
ACQUISITIONS = pytest.mark.parametrize("acquisition", [{}, AVERAGING], ids=["one-conversion", "averaging"])

# Rocking about the balance centre from rest: omega = rate sin(w t) (1 - exp(-t / tau)), so the
# angular acceleration starts at zero and stays smooth. Roll is driven harder: its moment of
# inertia is 2 % of the others and its error must stand out of the load the observer allows.
ROCKING_RATE = np.array([6.0, 0.5, 0.3])  # rad/s
ROCKING_W = 2.0 * math.pi * np.array([5.0, 4.0, 6.0])  # rad/s
ROCKING_TAU = 0.02  # s


def inertial_wrench(moments: np.ndarray, omega: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """``I a + v x* I v`` of a store of principal ``moments`` turning about its centre of mass at the origin."""
    inertia = pin.Inertia(STORE_MASS, np.zeros(3), np.diag(moments))
    v = pin.Motion(np.zeros(3), np.asarray(omega, dtype=float))
    a = pin.Motion(np.zeros(3), np.asarray(alpha, dtype=float))
    return (inertia * a + v.cross(inertia * v)).vector


def rocking(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Angular velocity (rad/s) and its exact derivative (rad/s2) at ``t``."""
    envelope = 1.0 - math.exp(-t / ROCKING_TAU)
    envelope_rate = math.exp(-t / ROCKING_TAU) / ROCKING_TAU
    omega = ROCKING_RATE * np.sin(ROCKING_W * t) * envelope
    alpha = ROCKING_RATE * (ROCKING_W * np.cos(ROCKING_W * t) * envelope + np.sin(ROCKING_W * t) * envelope_rate)
    return omega, alpha


def noise_free_balance(acquisition: dict) -> tuple[BalanceParameters, BalanceCore]:
    """The believed balance (with its noise, for the observer's design) and a noise-free core of it."""
    params = BalanceParameters.default(**acquisition)
    balance = BalanceCore(params.replace(noise_std=np.zeros(6), lsb=np.zeros(6)))
    balance.reset(np.zeros(6))
    return params, balance


def rocking_run(acquisition: dict, identify: bool, samples: int = 300) -> tuple[np.ndarray, np.ndarray, list]:
    """Levels and identified errors per sample, and the observer's inputs (inertial, reading, regressor)."""
    params, balance = noise_free_balance(acquisition)
    observer = BalanceLoadObserver(params, DT, SUBSTEPS, BANDWIDTH_HZ, 2,
                                   inertia_prior=0.2 * BELIEVED_MOMENTS if identify else None)
    observer.reset(balance.measured.copy(), np.zeros(6))
    levels, thetas, inputs = [], [], []
    true_prev = inertial_wrench(TRUE_MOMENTS, *rocking(0.0))
    for k in range(1, samples + 1):
        omega, alpha = rocking(k * DT)
        true_now = inertial_wrench(TRUE_MOMENTS, omega, alpha)
        for i in range(1, SUBSTEPS + 1):  # the wrench interpolated inside the sample, as the observer models it
            balance.step(DT / SUBSTEPS, true_prev + (i / SUBSTEPS) * (true_now - true_prev))
        true_prev = true_now
        believed = inertial_wrench(BELIEVED_MOMENTS, omega, alpha)
        regressor = inertia_regressor(omega, alpha) if identify else None
        observer.update(believed, balance.measured, regressor)
        inputs.append((believed, balance.measured.copy(), regressor))
        levels.append(observer.level.copy())
        thetas.append(observer.identifier.theta.copy() if identify else np.zeros(3))
    return np.array(levels), np.array(thetas), inputs


def test_regressor_times_the_moments_is_the_difference_of_pinocchio_inertial_wrenches():
    rng = np.random.default_rng(1969)
    for _ in range(20):
        base = rng.uniform(0.01, 0.5, 3)
        theta = rng.uniform(-0.9, 2.0, 3) * base  # both inertias positive
        v = pin.Motion(rng.normal(0.0, 2.0, 6))
        a = pin.Motion(rng.normal(0.0, 5.0, 6))
        mass = rng.uniform(0.5, 10.0)
        heavy = pin.Inertia(mass, np.zeros(3), np.diag(base + theta))
        light = pin.Inertia(mass, np.zeros(3), np.diag(base))
        difference = (heavy * a + v.cross(heavy * v)).vector - (light * a + v.cross(light * v)).vector
        phi = inertia_regressor(v.angular, a.angular)
        np.testing.assert_allclose(phi @ theta, difference, rtol=0.0, atol=1e-12)
        np.testing.assert_array_equal(phi[:3], 0.0)  # a moment of inertia carries no force
        out = np.full((6, 3), np.nan)  # a stale buffer is overwritten everywhere
        assert inertia_regressor(v.angular, a.angular, out) is out
        np.testing.assert_array_equal(out, phi)


@ACQUISITIONS
def test_identification_finds_the_inertia_error_and_keeps_the_load_level_at_zero(acquisition):
    """No load on the store: the balance reads the true store's inertial wrench. With
    identification theta converges to believed - true (measured at 0.3 s: within 0.34 %, 0.07 %,
    0.06 % of the true moments; 0.09 %, 0.02 %, 0.01 % with averaging) and the level stays below
    4.5 mN, 5.2 mN m; without it the level is the inertia error's wrench (peaks 0.11, 0.40,
    0.36 N m, 28 to 177 times the identified run's), followed within 4.7 % of its peak after 0.1 s."""
    levels, thetas, _ = rocking_run(acquisition, identify=True)
    plain, _, _ = rocking_run(acquisition, identify=False)
    assert np.all(np.abs(thetas[-1] - INERTIA_ERROR) < 0.01 * TRUE_MOMENTS)  # a wrong sign or none: 20 %, 10 %
    assert np.abs(levels).max() < 0.015  # N, N m (measured 4.5 mN, 5.2 mN m)
    motions = [rocking(k * DT) for k in range(1, len(plain) + 1)]
    absorbed = np.array([inertial_wrench(BELIEVED_MOMENTS, *m) - inertial_wrench(TRUE_MOMENTS, *m) for m in motions])
    peak = np.abs(absorbed[:, 3:]).max(axis=0)
    assert np.all(np.abs(plain[100:, 3:] - absorbed[100:, 3:]).max(axis=0) < 0.1 * peak)
    excursion, plain_excursion = np.abs(levels[:, 3:]).max(axis=0), np.abs(plain[:, 3:]).max(axis=0)
    assert np.all(plain_excursion > 0.1) and np.all(plain_excursion > 10.0 * excursion)  # measured ratios >= 27


def jump_start(acquisition: dict, jump: bool) -> np.ndarray:
    """Identified error after one sample of constant angular acceleration from rest (5 samples at rest first)."""
    alpha = np.array([200.0, 12.0, -10.0])  # rad/s2, from the sample's start on
    params, balance = noise_free_balance(acquisition)
    observer = BalanceLoadObserver(params, DT, SUBSTEPS, BANDWIDTH_HZ, 2, inertia_prior=0.2 * BELIEVED_MOMENTS)
    observer.reset(balance.measured.copy(), np.zeros(6))
    rest = inertia_regressor(np.zeros(3), np.zeros(3))
    for _ in range(5):
        for _ in range(SUBSTEPS):
            balance.step(DT / SUBSTEPS, np.zeros(6))
        observer.update(np.zeros(6), balance.measured, rest)
    for i in range(1, SUBSTEPS + 1):  # each balance step holds the wrench of its end
        t = i * DT / SUBSTEPS
        balance.step(DT / SUBSTEPS, inertial_wrench(TRUE_MOMENTS, alpha * t, alpha))
    omega = alpha * DT
    observer.update(inertial_wrench(BELIEVED_MOMENTS, omega, alpha), balance.measured,
                    inertia_regressor(omega, alpha), jump=jump)
    return observer.identifier.theta.copy()


@ACQUISITIONS
def test_a_jump_of_the_acceleration_is_read_as_the_inertias(acquisition):
    """Remaining error after the first sample, per unit inertia error: held (jump) 0.003, 0.37,
    0.51 (0.002, 0.40, 0.54 with averaging); interpolated from rest 4.97, 2.99, 2.35 (6.59, 3.08,
    2.37), the wrong way. The roll moment, whose load the observer allows least, is found at once;
    an identifier that interpolates the regressor from rest while the observer holds the inertial
    wrench leaves 0.49 (0.65) of it."""
    held = np.abs(jump_start(acquisition, True) - INERTIA_ERROR) / INERTIA_ERROR
    interpolated = np.abs(jump_start(acquisition, False) - INERTIA_ERROR) / INERTIA_ERROR
    assert np.all(held < [0.05, 0.7, 0.7])
    assert np.all(interpolated > 2.0)
    assert np.all(interpolated > 3.0 * held)


def test_a_restored_snapshot_repeats_the_identification_exactly():
    _, _, inputs = rocking_run({}, identify=True, samples=60)
    params = BalanceParameters.default()
    observer = BalanceLoadObserver(params, DT, SUBSTEPS, BANDWIDTH_HZ, 2, inertia_prior=0.2 * BELIEVED_MOMENTS)
    observer.reset(np.zeros(6), np.zeros(6))
    for believed, reading, regressor in inputs[:40]:
        observer.update(believed, reading, regressor)
    snapshot = observer.get_state()
    theta_at_snapshot = observer.identifier.theta.copy()

    def replay() -> tuple[np.ndarray, ...]:
        for believed, reading, regressor in inputs[40:]:
            observer.update(believed, reading, regressor)
        identifier = observer.identifier
        return (observer.level.copy(), observer.rate.copy(), identifier.theta.copy(), identifier.covariance.copy(),
                identifier.sensitivity.copy())

    first = replay()
    assert np.abs(first[2] - theta_at_snapshot).max() > 1e-6  # the replayed samples do move the estimate
    observer.set_state(snapshot)
    np.testing.assert_array_equal(observer.identifier.theta, theta_at_snapshot)
    second = replay()
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a, b)
    observer.set_state(snapshot)  # the snapshot stays reusable
    for a, b in zip(first, replay()):
        np.testing.assert_array_equal(a, b)
    observer.reset(np.zeros(6), np.zeros(6))
    np.testing.assert_array_equal(observer.identifier.theta, 0.0)
    np.testing.assert_array_equal(observer.identifier.covariance, np.diag((0.2 * BELIEVED_MOMENTS) ** 2))


def test_set_rotational_inertia_matches_a_mechanism_built_on_that_store():
    store = basic_finner_store()
    moments = np.array([0.0071, 0.318, 0.305])
    inertia = np.diag(moments)
    mechanism = MssMechanism(ArmModel(store))
    fresh = MssMechanism(ArmModel(replace(store, inertia=tuple(inertia.ravel()))))
    q = inverse_kinematics(fresh.arm, (2.2, 2.0, 0.75, -0.349, 0.524, 0.0))
    qd = np.array([0.3, -0.2, 0.05, 0.6, -0.4, 1.5])
    qdd = np.array([-2.0, 1.5, 0.4, 8.0, -6.0, 20.0])
    load = np.array([12.0, -5.0, 30.0, 0.4, -2.0, 1.1])
    for mech in (mechanism, fresh):
        mech.update(q, qd, qdd)
    before_wrench = mechanism.inertial_wrench().copy()
    before_efforts = mechanism.inverse_dynamics(q, qd, qdd, load)
    mechanism.set_rotational_inertia(inertia)
    expected_wrench, expected_efforts = fresh.inertial_wrench(), fresh.inverse_dynamics(q, qd, qdd, load)
    wrench_atol, efforts_atol = 1e-9 * np.abs(expected_wrench).max(), 1e-9 * np.abs(expected_efforts).max()
    # the change is far above the tolerance (measured 2e6 and 5e4 times): the comparison below can fail
    assert np.abs(before_wrench - expected_wrench).max() > 1e3 * wrench_atol
    assert np.abs(before_efforts - expected_efforts).max() > 1e3 * efforts_atol
    np.testing.assert_allclose(mechanism.inertial_wrench(), expected_wrench, rtol=1e-9, atol=wrench_atol)
    np.testing.assert_allclose(mechanism.inverse_dynamics(q, qd, qdd, load), expected_efforts,
                               rtol=1e-9, atol=efforts_atol)
    np.testing.assert_array_equal(mechanism.rotational_inertia, inertia)
    mechanism.rotational_inertia[0, 0] = 99.0  # a copy
    np.testing.assert_array_equal(mechanism.rotational_inertia, inertia)


def test_set_rotational_inertia_leaves_the_arm_and_other_mechanisms_on_it_alone():
    arm = ArmModel(basic_finner_store())
    q = inverse_kinematics(arm, (2.2, 2.0, 0.75, -0.349, 0.524, 0.0))
    qd, qdd = np.full(6, 0.3), np.full(6, 2.0)
    before = arm.rnea(q, qd, qdd)
    believed = MssMechanism(arm)
    believed.set_rotational_inertia(np.diag([0.0071, 0.318, 0.305]))
    np.testing.assert_array_equal(arm.rnea(q, qd, qdd), before)
    other = MssMechanism(arm)
    np.testing.assert_array_equal(other.inverse_dynamics(q, qd, qdd, np.zeros(6)),
                                  MssMechanism(ArmModel(basic_finner_store())).inverse_dynamics(q, qd, qdd, np.zeros(6)))
