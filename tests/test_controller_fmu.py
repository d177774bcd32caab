"""Force-controller FMU: built with the project pipeline, run through fmpy against the core
(bit for bit, in a loop with the plant core), model description, state rollback, bad parameters."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import replace
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from components.actuator.sizing import joint_sizing
from components.build import build_slave_file
from components.controller.captive import captive_estimates, weigh_with_tare
from components.controller.core import ForceController, FreeFlightLaw, FreeFlightSettings, WrenchProfile
from components.controller.mechanism import MssMechanism
from components.plant.core import PlantCore
from components.plant.friction import NO_FRICTION
from components.plant.model import ArmModel
from components.plant.store import basic_finner_store

SLAVE = Path(__file__).resolve().parents[1] / "components" / "controller" / "controller_fmu.py"
DEG = math.pi / 180.0
Q, QD, W_MEAS = ([f"{b}[{i}]" for i in range(1, 7)] for b in ("q", "qd", "w_meas"))
TAU, W_DES = [f"tau[{i}]" for i in range(1, 7)], [f"w_des[{i}]" for i in range(1, 7)]
PARAMETERS = {"law": 1, "store_mass_model": 5.5, "actuator_lag": True, "aero_filter_hz": 30.0,
              "disturbance_filter_hz": 80.0, "release_time": 0.004}


@pytest.fixture(scope="module")
def fmu(tmp_path_factory) -> Path:
    return build_slave_file(SLAVE, tmp_path_factory.mktemp("controller_fmu"), force=True)


_EXTRACTED: dict[Path, str] = {}


def extracted(path: Path) -> str:
    """Extract once per FMU, beside it (pytest removes the folder)."""
    if path not in _EXTRACTED:
        _EXTRACTED[path] = fmpy.extract(str(path), unzipdir=str(path.with_suffix("")))
    return _EXTRACTED[path]


class Instance:
    """An initialised controller instance with name-based access."""

    def __init__(self, path: Path, parameters: dict, inputs: tuple | None = None):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=extracted(path),
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName="controller")
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for name, value in parameters.items():
            if isinstance(value, bool):
                self.slave.setBoolean([self.vr[name]], [value])
            elif isinstance(value, int):
                self.slave.setInteger([self.vr[name]], [value])
            else:
                self.slave.setReal([self.vr[name]], [float(value)])
        if inputs is not None:
            self.set_inputs(*inputs)
        self.initial = self.outputs()  # read in initialization mode, as a master propagating values does
        self.slave.exitInitializationMode()

    def set_inputs(self, q, qd, w) -> None:
        names = Q + QD + W_MEAS
        self.slave.setReal([self.vr[n] for n in names], list(map(float, np.concatenate([q, qd, w]))))

    def outputs(self) -> np.ndarray:
        return np.array(self.slave.getReal([self.vr[n] for n in TAU + W_DES]))

    def step(self, t: float, q, qd, w) -> np.ndarray:
        self.set_inputs(q, qd, w)
        self.slave.doStep(t, 1e-3)
        return self.outputs()


def core_controller(lag_compensation: float = 1.0) -> ForceController:
    mech = MssMechanism(ArmModel(basic_finner_store(5.5)))
    settings = FreeFlightSettings(aero_filter_hz=30.0, disturbance_filter_hz=80.0,
                                  actuator_bandwidth_hz=tuple(joint_sizing(j).bandwidth_hz for j in range(1, 7)),
                                  initial_load=(0.0,) * 6, initial_disturbance=(0.0,) * 6,
                                  lag_compensation=lag_compensation)
    law = FreeFlightLaw(mech, settings, 1e-3, [joint_sizing(j).geometry for j in range(1, 7)])
    return ForceController(mech, law, WrenchProfile(release_time=0.004))


def test_model_description_declares_units_and_no_direct_feedthrough(fmu):
    md = read_model_description(fmu)
    variables = {v.name: v for v in md.modelVariables}
    assert variables["tau[3]"].unit == "N" and variables["tau[1]"].unit == "N.m"
    assert variables["w_meas[5]"].unit == "N.m" and variables["q[3]"].unit == "m"
    assert all(variables[n].causality == "output"
               for n in TAU + W_DES + ["tau_rate[1]", "w_err[1]", "f_aero_est[6]", "released"])
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    outputs = root.find("ModelStructure/Outputs")
    assert outputs is not None and len(outputs) == 34  # 5 x 6 wrench and effort signals, 3 moments of inertia, released
    assert variables["tau_rate[3]"].unit == "N/s" and variables["tau_rate[4]"].unit == "N.m/s"
    assert all(unknown.get("dependencies") == "" for unknown in outputs)


def test_fmu_matches_the_core_in_a_plant_loop_and_replays_after_a_state_restore(fmu):
    arm = ArmModel(basic_finner_store(5.0))
    plant = PlantCore(arm, friction=NO_FRICTION)
    plant.set_pose((2.2, 2.0, 0.75, -20.0 * DEG, 30.0 * DEG, 0.0))
    start = (plant.q.copy(), plant.v.copy(), plant.balance_wrench.copy())
    instance, core = Instance(fmu, PARAMETERS, start), core_controller()
    # during initialisation: a first sample on the inputs, efforts not lag-compensated
    preview = core_controller(lag_compensation=0.0)
    np.testing.assert_array_equal(instance.initial[:6], preview.step(0.0, *start, np.zeros(6)))
    core.law.reset_actuators(instance.initial[:6], start[0])  # the actuators settle on them
    saved, replay = None, []
    for k in range(12):
        t = k * 1e-3
        inputs = (plant.q.copy(), plant.v.copy(), plant.balance_wrench.copy())
        from_fmu = instance.step(t, *inputs)
        from_core = core.step(t, *inputs, np.zeros(6))
        np.testing.assert_array_equal(from_fmu[:6], from_core)
        np.testing.assert_array_equal(from_fmu[6:], core.w_des)
        if k == 6:
            saved = instance.slave.getFMUstate()
        if k >= 7:
            replay.append((t, inputs, from_fmu))
        plant.step(1e-3, from_core.copy())
    instance.slave.setFMUstate(saved)
    for t, inputs, expected in replay:
        np.testing.assert_array_equal(instance.step(t, *inputs), expected)
    instance.slave.freeFMUstate(saved)
    instance.slave.terminate()
    instance.slave.freeInstance()


def test_fmu_with_demand_ramps_and_a_tare_matches_the_core_with_the_weighed_store(fmu):
    """drive_substeps 2, extrapolated accelerations, a wind-off tare: tau and tau_rate as the core's."""
    pose = (2.2, 2.0, 0.75, -20.0 * DEG, 30.0 * DEG, 0.0)
    captive = captive_estimates(pose, 0.2, 5.0, 5.5)
    parameters = dict(PARAMETERS, drive_substeps=2, acceleration_extrapolation=True,
                      **{f"w_tare[{i + 1}]": x for i, x in enumerate(captive.tare)},
                      **{f"w_aero0[{i + 1}]": x for i, x in enumerate(captive.aero_load)})
    plant = PlantCore(ArmModel(basic_finner_store(5.0)), friction=NO_FRICTION)
    plant.set_pose(pose)
    start = (plant.q.copy(), plant.v.copy(), plant.balance_wrench.copy())
    instance = Instance(fmu, parameters, start)
    mass, load = weigh_with_tare(captive.aero_load, captive.tare, 5.5)
    store = replace(basic_finner_store(5.5), mass=mass)  # weighed mass, believed rotational inertia
    mech = MssMechanism(ArmModel(store))
    settings = FreeFlightSettings(aero_filter_hz=30.0, disturbance_filter_hz=80.0,
                                  actuator_bandwidth_hz=tuple(joint_sizing(j).bandwidth_hz for j in range(1, 7)),
                                  initial_load=tuple(load), initial_disturbance=(0.0,) * 6,
                                  drive_substeps=2, extrapolate_acceleration=True)
    law = FreeFlightLaw(mech, settings, 1e-3, [joint_sizing(j).geometry for j in range(1, 7)])
    core = ForceController(mech, law, WrenchProfile(release_time=0.004))
    law.reset_actuators(instance.initial[:6], start[0])
    rates = [instance.vr[f"tau_rate[{i}]"] for i in range(1, 7)]
    for k in range(10):
        inputs = (plant.q.copy(), plant.v.copy(), plant.balance_wrench.copy())
        from_fmu = instance.step(k * 1e-3, *inputs)
        demand = core.step(k * 1e-3, *inputs, np.zeros(6)).copy()
        np.testing.assert_array_equal(from_fmu[:6], demand)
        np.testing.assert_array_equal(instance.slave.getReal(rates), law.demand_rate)
        for i in range(2):
            plant.step(5e-4, demand + law.demand_rate * (i + 0.5) * 5e-4)
    assert np.abs(law.demand_rate).max() > 0.0
    instance.slave.terminate()
    instance.slave.freeInstance()


def test_an_unknown_law_is_refused_when_initialisation_ends(fmu):
    with pytest.raises(FMICallException):
        Instance(fmu, {"law": 7})


def test_fmu_takes_the_inertial_tares_moments_and_reports_the_believed_ones(fmu):
    estimate = [f"store_inertia_est[{i}]" for i in range(1, 4)]
    believed = np.diag(basic_finner_store(5.5).inertia_matrix())  # from store_mass_model
    instance = Instance(fmu, PARAMETERS)
    np.testing.assert_allclose(instance.slave.getReal([instance.vr[n] for n in estimate]), believed, rtol=1e-12)
    instance.slave.terminate()
    instance.slave.freeInstance()
    tared = (0.0055, 0.288, 0.291)
    instance = Instance(fmu, dict(PARAMETERS, **{f"store_inertia_model[{i + 1}]": x for i, x in enumerate(tared)}))
    np.testing.assert_allclose(instance.slave.getReal([instance.vr[n] for n in estimate]), tared, rtol=1e-12)
    md = read_model_description(fmu)
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["store_inertia_est[1]"] == units["store_inertia_model[3]"] == "kg.m2"
    instance.slave.terminate()
    instance.slave.freeInstance()


def test_a_non_positive_tared_moment_of_inertia_is_refused_when_initialisation_ends(fmu):
    with pytest.raises(FMICallException):
        Instance(fmu, dict(PARAMETERS, **{"store_inertia_model[1]": 0.0055, "store_inertia_model[2]": -0.3,
                                         "store_inertia_model[3]": 0.3}))


def test_an_excitation_without_a_frequency_is_refused_when_initialisation_ends(fmu):
    with pytest.raises(FMICallException):
        Instance(fmu, dict(PARAMETERS, **{"excitation_moment[2]": 3.0, "excitation_hz[2]": 0.0}))
