"""The controller's aerodynamic prediction against the plant's kinematics and the aerodynamic module."""

from __future__ import annotations

import numpy as np
import pytest

from components.aero.core import AeroCore, FlowConditions
from components.aero.tables import CoefficientTable
from components.controller.aero_model import AeroLoadModel
from components.controller.core import FreeFlightLaw, FreeFlightSettings
from components.controller.mechanism import MssMechanism
from components.plant.core import PlantCore
from components.plant.kinematics import inverse_kinematics
from components.plant.model import ArmModel
from components.plant.store import basic_finner_store

CASE3_POSE = (2.2, 2.0, 0.75, -0.3490658504, 0.5235987756, 0.0)
RATES = np.array([0.4, -0.7, 0.3, 1.5, -2.0, 0.8])  # rad/s, m/s: the store moving at several m/s


@pytest.fixture(scope="module")
def moving_store():
    """Joint state and the pose and velocity the plant reports for it (what the aero module reads)."""
    plant = PlantCore(ArmModel(basic_finner_store(5.0)))
    q = plant.set_pose(CASE3_POSE)
    plant.reset(q, RATES)
    return q, RATES.copy(), plant.pose.copy(), plant.velocity.copy()


@pytest.mark.parametrize("interpolation", ["pchip", "linear"])
def test_prediction_is_the_aero_modules_wrench_at_the_plants_pose_and_velocity(moving_store, interpolation):
    q, qd, pose, velocity = moving_store
    truth = AeroCore(CoefficientTable.from_csv(interpolation=interpolation), flow=FlowConditions(mach=0.2))
    expected = truth.compute_pose(pose, velocity).wrench
    assert np.linalg.norm(velocity[:3]) > 1.0  # the store's own motion changes the incidence
    model = AeroLoadModel(ArmModel(basic_finner_store(5.5)), mach=0.2, interpolation=interpolation)
    np.testing.assert_allclose(model.load(q, qd), expected, rtol=1e-12, atol=1e-10)
    scaled = AeroLoadModel(ArmModel(), mach=0.2, scale=0.9, interpolation=interpolation)
    np.testing.assert_allclose(scaled.load(q, qd), 0.9 * expected, rtol=1e-12, atol=1e-10)


def test_linear_and_pchip_predictions_differ_between_the_table_nodes(moving_store):
    q, qd, _, _ = moving_store
    linear = AeroLoadModel(ArmModel(), mach=0.2, interpolation="linear").load(q, qd)
    pchip = AeroLoadModel(ArmModel(), mach=0.2, interpolation="pchip").load(q, qd)
    assert np.abs(linear - pchip).max() > 1e-3  # N: a prediction error, not the same model


def test_wind_off_predicts_no_load_on_a_store_at_rest(moving_store):
    q, qd, _, _ = moving_store
    model = AeroLoadModel(ArmModel(), mach=0.0)
    assert not model.load(q, np.zeros(6)).any()
    assert model.load(q, qd).any()  # a moving store meets still air


def test_negative_scale_is_refused():
    with pytest.raises(ValueError, match="scale"):
        AeroLoadModel(ArmModel(), mach=0.2, scale=-1.0)


def test_the_law_tracks_the_residual_of_the_prediction_from_the_captive_load():
    """At release the tracked load is the captive load minus the prediction; the load met is still the whole."""
    arm = ArmModel(basic_finner_store(5.0))
    q = inverse_kinematics(arm, CASE3_POSE)
    model = AeroLoadModel(arm, mach=0.2, scale=0.9)
    captive = np.array([-25.7, 135.3, -181.3, -0.87, -28.8, -22.1])
    settings = FreeFlightSettings(initial_load=tuple(captive), drive_substeps=2)
    law = FreeFlightLaw(MssMechanism(ArmModel(basic_finner_store(5.0))), settings, 1e-3, aero_model=model)
    mech = law.mechanism
    mech.update(q, np.zeros(6), np.zeros(6))
    law.step(q, np.zeros(6), -captive + mech.inertial_wrench(), np.zeros(6), True)
    np.testing.assert_allclose(law.aero.level, captive - model.load(q, np.zeros(6)), atol=1e-12)
    np.testing.assert_allclose(law._load_start, captive, atol=1e-12)  # the ramp starts on the whole load
    state = law.get_state()
    assert isinstance(state["_model_read"], np.ndarray)


def test_prediction_with_a_balance_model_needs_the_observer():
    """The tracker would compare a sensed inertial wrench with an unsensed prediction (41 N in Case 3)."""
    from components.balance.core import BalanceCore, BalanceParameters

    arm = ArmModel(basic_finner_store(5.0))
    model = AeroLoadModel(arm, mach=0.2, scale=0.9)
    sensor = BalanceCore(BalanceParameters.default().replace(noise_std=0.0, lsb=0.0, range=np.inf))
    with pytest.raises(ValueError, match="needs the load observer"):
        FreeFlightLaw(MssMechanism(arm), FreeFlightSettings(), 1e-3, sensor_model=sensor, aero_model=model)
