"""Planned get/set of FastExchangeMixin against pythonfmu's plain loop.

The plain path is ``Fmi2Slave.get_real`` and friends, called on subclasses
that restore them; a short co-simulation (plant with five revolute actuators,
and the free flight) is run both ways and every value read compared bit for
bit, types included.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Integer, Real

from components.actuator.actuator_fmu import MssActuator
from components.common.exchange import FastExchangeMixin
from components.freeflight.freeflight_fmu import StoreFreeFlight
from components.plant.plant_fmu import MssPlant, plant_core

DEG = math.pi / 180.0
REVOLUTE = (1, 2, 4, 5, 6)
PLAIN_METHODS = ("get_real", "set_real", "get_integer", "set_integer", "get_boolean", "set_boolean")


def plain(cls: type) -> type:
    """``cls`` with pythonfmu's own get/set methods."""
    return type(f"Plain{cls.__name__}", (cls,), {name: getattr(Fmi2Slave, name) for name in PLAIN_METHODS})


def refs(slave: Fmi2Slave, *names: str) -> list[int]:
    by_name = {var.name: vr for vr, var in slave.vars.items()}
    return [by_name[name] for name in names]


def outputs(slave: Fmi2Slave, kind: type) -> list[int]:
    return [vr for vr, var in slave.vars.items() if var.causality == Fmi2Causality.output and isinstance(var, kind)]


def read(slave: Fmi2Slave) -> list:
    """Every output as a master reads it: Reals in one call, then each Boolean alone."""
    values = slave.get_real(outputs(slave, Real))
    for vr in outputs(slave, Boolean):
        values += slave.get_boolean([vr])
    return values


def typed(values: list) -> list:
    return [(type(value), value) for value in values]


def cosimulate_mss(fast: bool, steps: int = 12) -> list:
    """Plant and the revolute actuators in a loop, joint 3 held by a constant force; all outputs."""
    plant = (MssPlant if fast else plain(MssPlant))(instance_name="plant")
    actuators = {j: (MssActuator if fast else plain(MssActuator))(instance_name=f"act{j}") for j in REVOLUTE}
    plant.set_real(refs(plant, "x0", "y0", "z0", "yaw0", "pitch0"), [2.2, 2.0, 0.75, -20 * DEG, 30 * DEG])
    plant.set_real(refs(plant, "substep"), [1e-3])
    hold = plant_core(5.0, True, 1e-3, 0.0).arm.gravity_torques(plant._core.q)
    for joint, act in actuators.items():
        act.set_integer(refs(act, "joint"), [joint])
        act.set_real(refs(act, "demand"), [float(hold[joint - 1])])
    plant.enter_initialization_mode()
    plant.exit_initialization_mode()
    tau = refs(plant, *(f"tau[{i}]" for i in range(1, 7)))
    loads = refs(plant, "f_store[1]", "f_store[3]", "f_store[5]", "f_link3[1]", "f_link4[2]")
    joint_state = refs(plant, *(f"q[{i}]" for i in range(1, 7)), *(f"qd[{i}]" for i in range(1, 7)))
    records = []
    for act in actuators.values():
        act.enter_initialization_mode()
        act.exit_initialization_mode()
    for k in range(steps):
        t = k * 5e-4
        state = plant.get_real(joint_state)
        efforts = [0.0] * 6
        for joint, act in actuators.items():
            demand = float(hold[joint - 1]) * (1.0 + 0.3 * math.sin(900.0 * t))
            act.set_real(refs(act, "demand", "q", "qd"), [demand, state[joint - 1], state[joint + 5]])
            act.do_step(t, 5e-4)
            efforts[joint - 1] = act.get_real(refs(act, "effort"))[0]
            records.append(read(act))
        efforts[2] = float(hold[2])
        plant.set_real(tau, efforts)
        plant.set_real(loads, [3.0, -40.0, 2.0 * math.cos(700.0 * t), 5.0, -1.5])
        assert plant.do_step(t, 5e-4)
        records.append(read(plant))
    return records


def test_mss_loop_reads_bit_for_bit_what_the_plain_path_reads():
    fast, reference = cosimulate_mss(True), cosimulate_mss(False)
    assert typed(sum(fast, [])) == typed(sum(reference, []))
    assert {type(value) for value in sum(fast, [])} == {float, bool}


def test_free_flight_reads_bit_for_bit_what_the_plain_path_reads():
    runs = []
    for cls in (StoreFreeFlight, plain(StoreFreeFlight)):
        slave = cls(instance_name="freeflight")
        slave.set_real(refs(slave, *(f"pose0[{i}]" for i in range(1, 7))), [2.2, 2.0, 0.75, -0.35, 0.52, 0.0])
        slave.set_real(refs(slave, "vel0[1]", "mach"), [1.0, 0.2])
        values = [read(slave)]  # before initialisation: the initial pose and velocity
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        for k in range(6):
            slave.do_step(k * 1e-3, 1e-3)
            values.append(read(slave))
        runs.append(values)
    assert typed(sum(runs[0], [])) == typed(sum(runs[1], []))
    assert runs[0][0][:7] == [2.2, 2.0, 0.75, -0.35, 0.52, 0.0, 1.0]
    assert runs[0][-1] != runs[0][0]


def test_the_plans_read_the_backing_arrays():
    plant = MssPlant(instance_name="plant")
    q = refs(plant, *(f"q[{i}]" for i in range(1, 7)))
    # out of order, repeated and mixed with a getter-read variable
    request = [q[4], q[1], refs(plant, "l_link3")[0], q[1], refs(plant, "pose[3]")[0]]
    core = plant._core
    assert plant.get_real(request) == [core.q[4], core.q[1], core.link3_length, core.q[1], core.pose[2]]
    assert plant.get_real(request[:1]) == [core.q[4]]
    assert tuple(request) in plant._get_plans[Real]


@pytest.mark.parametrize("cls", [MssPlant, MssActuator, StoreFreeFlight])
def test_errors_are_those_of_the_plain_path(cls):
    fast, reference = cls(instance_name="fast"), plain(cls)(instance_name="plain")
    real = outputs(fast, Real)[:3]
    boolean = outputs(fast, Boolean)[0]
    unknown = len(fast.vars) + 5
    fast.get_real(real)  # a plan for the valid request exists: it must not hide the errors
    for call, args in (("get_real", (real + [boolean],)), ("get_real", ([unknown],)),
                       ("get_boolean", ([real[0]],)), ("get_integer", ([real[0]],)),
                       ("set_real", ([boolean], [1.0])), ("set_real", ([unknown], [1.0])),
                       ("set_real", (real[:1], [1.0])),  # an output: no setter
                       ("set_boolean", ([real[0]], [True]))):
        with pytest.raises((TypeError, KeyError)) as raised:
            getattr(fast, call)(*args)
        with pytest.raises(raised.type) as expected:
            getattr(reference, call)(*args)
        assert str(raised.value) == str(expected.value)


def test_plant_outputs_follow_a_rebuilt_core_and_a_restored_state():
    plant = MssPlant(instance_name="plant")
    q = refs(plant, *(f"q[{i}]" for i in range(1, 7)), "w_bal[3]", "pose[1]")
    tau = refs(plant, *(f"tau[{i}]" for i in range(1, 7)))
    initial = plant.get_real(q)  # plans made with the core of __init__
    plant.set_real(refs(plant, "x0"), [2.0])
    plant.enter_initialization_mode()
    plant.exit_initialization_mode()  # a new core, with new arrays
    rebuilt = plant.get_real(q)
    assert rebuilt[:6] == plant._core.q.tolist() and rebuilt != initial
    assert rebuilt[7] == pytest.approx(2.0, abs=1e-12)
    plant.set_real(tau, plant._core.arm.gravity_torques(plant._core.q).tolist())
    plant.do_step(0.0, 5e-4)
    saved, at_save = plant._get_fmu_state(), plant.get_real(q)
    plant.set_real(tau, [0.0] * 6)
    plant.do_step(5e-4, 5e-4)
    plant.do_step(1e-3, 5e-4)
    assert plant.get_real(q) != at_save
    plant._set_fmu_state(saved)
    assert plant.get_real(q) == at_save
    assert plant.get_real(tau) == Fmi2Slave.get_real(plant, tau)
    plant._core = plant_core(5.0, False, 1e-3, 0.0)  # replaced outside the FMI calls
    assert plant.get_real(q)[:6] == [0.0] * 6


class _Resizable(FastExchangeMixin, Fmi2Slave):
    """A slave whose backing array is replaced by arrays of other contents and lengths."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values = np.array([1.0, 2.0, 3.0])
        self.count = 4
        self.register_real_array("x", "values", ["a", "b", "c"], causality=Fmi2Causality.input, start=0.0)
        self.register_real_array("y", lambda slave: slave.values[::-1].copy(), ["c", "b", "a"],
                                 causality=Fmi2Causality.output, initial=Fmi2Initial.exact)
        self.register_variable(Integer("count", causality=Fmi2Causality.parameter))

    def do_step(self, current_time, step_size):
        return True


def test_replaced_backing_arrays_are_read_and_written():
    slave = _Resizable(instance_name="toy")
    x, y = [0, 1, 2], [3, 4, 5]
    assert slave.get_real(x + y) == [1.0, 2.0, 3.0, 3.0, 2.0, 1.0]
    slave.set_real([2, 0], [30.0, 10.0])
    slave.values = np.array([7.0, 8.0, 9.0, 10.0])  # replaced, longer: the plans adapt
    assert slave.get_real(x + y) == [7.0, 8.0, 9.0, 10.0, 9.0, 8.0]
    slave.set_real([2, 0], [30.0, 10.0])
    assert slave.values.tolist() == [10.0, 8.0, 30.0, 10.0]
    slave.set_integer([6], [7])
    assert slave.get_integer([6]) == [7] and type(slave.get_integer([6])[0]) is int


def test_register_real_array_refuses_what_it_cannot_plan():
    slave = _Resizable(instance_name="toy")
    slave.ints = np.arange(3)
    with pytest.raises(TypeError, match="float64"):
        slave.register_real_array("n", "ints", ["a", "b", "c"], causality=Fmi2Causality.input)
    with pytest.raises(TypeError, match="3 elements"):
        slave.register_real_array("z", "values", ["a", "b"], causality=Fmi2Causality.input)
    with pytest.raises(TypeError, match="getter"):
        slave.register_real_array("w", "values", ["a", "b", "c"], getter=lambda: 0.0)


def test_a_replaced_getter_or_setter_is_used():
    slave = _Resizable(instance_name="toy")
    seen = []
    slave.vars[1].getter = lambda: 42.0
    slave.vars[2].setter = seen.append
    assert slave.get_real([0, 1, 2]) == [1.0, 42.0, 3.0]
    slave.set_real([0, 1, 2], [10.0, 20.0, 30.0])
    assert slave.values.tolist() == [10.0, 20.0, 3.0] and seen == [30.0]


def test_long_arrays_are_read_by_index():
    slave = _Resizable(instance_name="toy")
    slave.long = np.linspace(0.0, 3.9, 40)
    long = slave.register_real_array("long", "long", [f"element {i}" for i in range(40)],
                                     causality=Fmi2Causality.input, start=0.0)
    request = [long[39], 1, long[0], long[17]]
    assert typed(slave.get_real(request)) == typed(Fmi2Slave.get_real(slave, request))
    slave.long = slave.long[::-1].copy()
    assert slave.get_real(request) == [0.0, 2.0, 3.9, slave.long[17]]
