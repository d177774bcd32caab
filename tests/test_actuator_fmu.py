"""Actuator FMUs (revolute and prismatic): built with the project pipeline, run
through fmpy, compared bit for bit with the core; units; parameter checks;
state rollback."""

import math
from pathlib import Path

import fmpy
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from components.actuator import ActuatorCore, ActuatorParameters
from components.build import build_slave_file

HERE = Path(__file__).resolve().parents[1] / "components" / "actuator"
DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("actuator_fmu")
    revolute = build_slave_file(HERE / "actuator_fmu.py", out, force=True)
    prismatic = build_slave_file(HERE / "actuator_prismatic_fmu.py", out, force=True)
    return {
        "revolute": (revolute, fmpy.extract(str(revolute), unzipdir=str(out / "revolute"))),
        "prismatic": (prismatic, fmpy.extract(str(prismatic), unzipdir=str(out / "prismatic"))),
    }


class Instance:
    """An FMU instance with name-based access; initialised by :meth:`start`."""

    def __init__(self, fmu, name):
        path, unzipped = fmu
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()

    def set(self, name, value):
        if isinstance(value, bool):
            self.slave.setBoolean([self.vr[name]], [value])
        elif isinstance(value, int):
            self.slave.setInteger([self.vr[name]], [value])
        else:
            self.slave.setReal([self.vr[name]], [float(value)])

    def start(self, **values):
        for key, value in values.items():
            self.set(key, value)
        self.slave.exitInitializationMode()
        return self

    def step(self, t, h, demand, q, qd):
        self.slave.setReal([self.vr["demand"], self.vr["q"], self.vr["qd"]], [demand, q, qd])
        self.slave.doStep(t, h)
        return self.get("effort")

    def get(self, name):
        if name == "saturated":
            return bool(self.slave.getBoolean([self.vr[name]])[0])
        return self.slave.getReal([self.vr[name]])[0]

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def profile(k):
    """Demand (N.m), q (rad), qd (rad/s) at step k: a swing through the pitch range."""
    q = 72.5 * DEG + 20 * DEG * math.sin(0.02 * k)
    return 250.0 * math.sin(0.05 * k) + 40.0, q, 0.4 * math.cos(0.02 * k)


def test_model_descriptions(fmus):
    rev = {v.name: v for v in read_model_description(fmus["revolute"][0]).modelVariables}
    pri = {v.name: v for v in read_model_description(fmus["prismatic"][0]).modelVariables}
    assert (rev["demand"].unit, rev["effort"].unit, rev["q"].unit, rev["rod_force"].unit) == ("N.m", "N.m", "rad", "N")
    assert (pri["demand"].unit, pri["effort"].unit, pri["q"].unit, pri["qd"].unit) == ("N", "N", "m", "m/s")
    assert rev["saturated"].type == "Boolean" and rev["power"].unit == "W"
    for path, _ in fmus.values():
        md = read_model_description(path)
        assert all(u.dependencies == [] for u in md.outputs) and md.coSimulation.canGetAndSetFMUstate


def test_linear_pitch_actuator_matches_core_bit_for_bit(fmus):
    d0, q0, qd0 = profile(0)
    inst = Instance(fmus["revolute"], "a5").start(joint=5, order=2, demand=d0, q=q0, qd=qd0)
    core = ActuatorCore(ActuatorParameters.for_joint(5, order=2))
    assert inst.get("effort") == core.settle(d0, q0, qd0)
    saturated = []
    for k in range(300):
        demand, q, qd = profile(k)
        assert inst.step(k * 1e-3, 1e-3, demand, q, qd) == core.step(1e-3, demand, q, qd)
        assert inst.get("rod_force") == core.drive_effort and inst.get("rod_length") == core.position
        assert inst.get("power") == core.power and inst.get("saturated") == core.saturated
        saturated.append(core.saturated)
    assert any(saturated) and not all(saturated)  # the power limit (300 W) binds at times
    inst.close()


def test_rotary_joint_limits_from_parameters(fmus):
    inst = Instance(fmus["revolute"], "a4").start(joint=4, torque_max=100.0, bandwidth_hz=1e4)
    for k in range(20):
        inst.step(k * 1e-3, 1e-3, 200.0, 0.0, 0.0)
    assert inst.get("effort") == pytest.approx(100.0) and inst.get("saturated")
    assert inst.get("rod_force") == 0.0
    inst.close()
    # joint end stops given in rad
    inst = Instance(fmus["revolute"], "a6").start(joint=6, q_min=-0.5, q_max=0.5)
    assert inst.step(0.0, 1e-3, 5.0, 0.6, 0.0) == 0.0 and inst.get("saturated")
    inst.close()


def test_prismatic_actuator_matches_core(fmus):
    inst = Instance(fmus["prismatic"], "a3").start(demand=726.0, q=0.75)
    core = ActuatorCore(ActuatorParameters.for_joint(3))
    assert inst.get("effort") == core.settle(726.0, 0.75, 0.0) == 726.0
    for k in range(100):
        demand, q, qd = 726.0 + 500.0 * math.sin(0.1 * k), 0.75 - 1e-4 * k, -0.1
        assert inst.step(k * 1e-3, 1e-3, demand, q, qd) == core.step(1e-3, demand, q, qd)
    inst.close()


def test_parameters_that_do_not_fit_the_joint_are_refused_in_python():
    from components.actuator.actuator_fmu import MssActuator

    cases = [
        ({"joint": 1, "torque_max": 100.0}, "torque_max does not apply to joint 1.*rod_force_max"),
        ({"joint": 4, "rod_length_max": 1.0}, "rod_length_max does not apply to joint 4.*q_max"),
        ({"joint": 3}, "joint 3 is prismatic"),
        ({"joint": 2, "order": 3}, "order must be 1 or 2"),
    ]
    for values, message in cases:
        slave = MssActuator(instance_name="check")
        for key, value in values.items():
            setattr(slave, key, value)
        with pytest.raises(ValueError, match=message):
            slave.exit_initialization_mode()


def _exit_initialization_fails(fmu, **values) -> bool:
    inst = Instance(fmu, "bad")
    try:
        inst.start(**values)
        failed = False
    except FMICallException:
        failed = True
    if not failed:
        inst.close()
    # After fmi2Fatal (pythonfmu's status for any exception in the slave) FMI
    # allows no further call, not even fmi2FreeInstance; freeing it anyway was
    # seen to crash a later garbage collection of the process. The instance leaks.
    return failed


def test_refused_parameters_fail_the_fmi_call(fmus):
    assert _exit_initialization_fails(fmus["revolute"], joint=1, torque_max=100.0)
    assert not _exit_initialization_fails(fmus["revolute"], joint=1, rod_force_max=100.0)


def test_get_set_fmu_state_replays_bit_for_bit(fmus):
    inst = Instance(fmus["revolute"], "a1").start(joint=1, order=2)
    h = 1e-3

    def run(start, stop):
        out = []
        for k in range(start, stop):
            demand, q, qd = profile(k)
            out.append(inst.step(k * h, h, 10 * demand, q - 45 * DEG, qd))
        return out

    run(0, 30)
    state = inst.slave.getFMUstate()
    first = run(30, 60)
    inst.slave.setFMUstate(state)
    assert run(30, 60) == first
    inst.slave.freeFMUstate(state)
    inst.close()


def test_demand_ramp_is_sampled_at_the_middle_of_each_step_within_its_period(fmus):
    """demand_rate over a demand_period of 1 ms, stepped at 0.25 ms: the core fed
    demand + rate * (time into the period at the middle of the step), to rounding."""
    inst = Instance(fmus["revolute"], "a4").start(joint=4, demand_period=1e-3, demand=30.0, q=0.1)
    core = ActuatorCore(ActuatorParameters.for_joint(4))
    core.settle(30.0, 0.1, 0.0)
    h = 2.5e-4
    for k in range(12):
        sample, into = divmod(k, 4)
        demand, rate = 30.0 + 20.0 * sample, 4.0e4 * (-1) ** sample
        if into == 0:
            inst.slave.setReal([inst.vr["demand_rate"]], [rate])
        expected = core.step(h, demand + rate * (into + 0.5) * h, 0.1, 0.0)
        assert inst.step(k * h, h, demand, 0.1, 0.0) == pytest.approx(expected, rel=1e-12)
    inst.close()


def test_boolean_output_through_the_master(fmus, scenario):
    """The master reads the scalar Boolean outputs of an FMI 2.0 FMU in one fmi2GetBoolean call."""
    import shutil

    import numpy as np

    from cosim import simulate

    path = scenario("""
        experiment: {start: 0.0, stop: 0.02, step: 0.001}
        components:
          act: {fmu: act.fmu, parameters: {joint: 6, torque_max: 10.0, demand: 5.0}}
        outputs: [act.saturated, act.effort]
        events:
          - {time: 0.01, set: {act.demand: 100.0}}
    """)
    shutil.copy(fmus["revolute"][0], path.parent / "act.fmu")
    r = simulate(path).results
    flag, effort = r["act.saturated"], r["act.effort"]
    assert np.all(flag[r.time < 0.01] == 0.0) and flag[-1] == 1.0
    assert effort.max() <= 10.0 + 1e-9 and set(np.unique(flag)) == {0.0, 1.0}
