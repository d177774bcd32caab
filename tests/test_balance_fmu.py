"""Balance FMU: built with the project pipeline, run through fmpy, compared bit for
bit with the core; model description; state rollback; ideal mode's one-step hold."""

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from components.balance import BalanceCore, BalanceParameters
from components.build import build_slave_file

SLAVE = Path(__file__).resolve().parents[1] / "components" / "balance" / "balance_fmu.py"
W_TRUE = [f"w_true[{i}]" for i in range(1, 7)]
W_MEAS = [f"w_meas[{i}]" for i in range(1, 7)]


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return build_slave_file(SLAVE, tmp_path_factory.mktemp("balance_fmu"), force=True)


_EXTRACTED: dict[Path, str] = {}


def extracted(path: Path) -> str:
    """Extract once per FMU, beside it (pytest removes the folder)."""
    if path not in _EXTRACTED:
        _EXTRACTED[path] = fmpy.extract(str(path), unzipdir=str(path.with_suffix("")))
    return _EXTRACTED[path]


class Instance:
    """An initialised FMU instance with name-based access."""

    def __init__(self, path: Path, name: str, parameters: dict, inputs: dict):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=extracted(path),
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for key, value in {**parameters, **inputs}.items():
            self.set(key, value)
        self.slave.exitInitializationMode()

    def set(self, name, value):
        if isinstance(value, bool):
            self.slave.setBoolean([self.vr[name]], [value])
        elif isinstance(value, int):
            self.slave.setInteger([self.vr[name]], [value])
        else:
            self.slave.setReal([self.vr[name]], [float(value)])

    def set_inputs(self, w):
        self.slave.setReal([self.vr[n] for n in W_TRUE], list(map(float, w)))

    def measured(self):
        return np.array(self.slave.getReal([self.vr[n] for n in W_MEAS]))

    def overload(self):
        return bool(self.slave.getBoolean([self.vr["overload"]])[0])

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def input_profile(n):
    k = np.arange(n)[:, None]
    w = np.array([10.0, -30.0, 245.0, 0.5, 2.0, -1.0]) + np.array([5.0, 20.0, 40.0, 1.0, 3.0, 2.0]) * np.sin(0.05 * k)
    w[120:125, 0] = 450.0  # Fx above its 400 N range for 5 ms
    return w


def test_model_description(fmu):
    md = read_model_description(fmu)
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["w_true[1]"].unit == "N" and by_name["w_meas[5]"].unit == "N.m"
    assert by_name["wn[2]"].unit == "rad/s" and by_name["overload"].type == "Boolean"
    assert all(u.dependencies == [] for u in md.outputs)  # no direct feedthrough
    assert md.coSimulation.canGetAndSetFMUstate
    assert float(by_name["range[3]"].start) == 750.0


def test_fmu_matches_core_bit_for_bit(fmu):
    changes = {"seed": 7, "interaction_scale": 0.5, "noise_std[1]": 1.0, "wn[5]": 500.0}
    w = input_profile(200)
    inst = Instance(fmu, "b1", changes, dict(zip(W_TRUE, w[0])))
    defaults = BalanceParameters.default()
    wn = defaults.wn.copy()
    wn[4] = 500.0
    noise = defaults.noise_std.copy()
    noise[0] = 1.0
    params = defaults.replace(
        wn=wn, noise_std=noise, interaction=np.eye(6) + 0.5 * (defaults.interaction - np.eye(6)))
    core = BalanceCore(params, seed=7)
    np.testing.assert_array_equal(inst.measured(), core.reset(w[0]))
    overloads = []
    for k in range(1, 200):
        inst.set_inputs(w[k - 1])
        inst.slave.doStep(k * 1e-3 - 1e-3, 1e-3)
        np.testing.assert_array_equal(inst.measured(), core.step(1e-3, w[k - 1]))
        assert inst.overload() == core.overload
        overloads.append(inst.overload())
    assert not overloads[0] and overloads[-1]  # latched after the Fx spike
    inst.close()


@pytest.mark.parametrize("acquisition", [{}, {"reading_period": 2.5e-4, "average_over": 2e-3}])
def test_get_set_fmu_state_replays_noise_and_filter_bit_for_bit(fmu, acquisition):
    w = input_profile(60)
    inst = Instance(fmu, f"b2{len(acquisition)}", {"seed": 3, **acquisition}, dict(zip(W_TRUE, w[0])))
    h = 1e-3

    def run(start, stop):
        out = []
        for k in range(start, stop):
            inst.set_inputs(w[k])
            inst.slave.doStep(k * h, h)
            out.append(inst.measured())
        return np.array(out)

    run(0, 20)
    state = inst.slave.getFMUstate()
    first = run(20, 40)
    continued = run(40, 60)
    inst.slave.setFMUstate(state)
    second = run(20, 40)
    inst.slave.setFMUstate(state)
    third = run(20, 40)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, third)
    assert not np.array_equal(first, continued)
    inst.slave.freeFMUstate(state)
    inst.close()


def test_averaging_fmu_matches_the_averaging_core_bit_for_bit(fmu):
    w = input_profile(40)
    acquisition = {"reading_period": 2.5e-4, "average_over": 1e-3}
    inst = Instance(fmu, "b5", {"seed": 4, **acquisition}, dict(zip(W_TRUE, w[0])))
    core = BalanceCore(BalanceParameters.default(**acquisition), seed=4)
    np.testing.assert_array_equal(inst.measured(), core.reset(w[0]))
    for k in range(1, 40):
        inst.set_inputs(w[k - 1])
        inst.slave.doStep(k * 5e-4 - 5e-4, 5e-4)
        np.testing.assert_array_equal(inst.measured(), core.step(5e-4, w[k - 1]))
    inst.close()


def test_ideal_mode_holds_the_input_for_one_step(fmu):
    inst = Instance(fmu, "b3", {"ideal": True}, {})
    np.testing.assert_array_equal(inst.measured(), np.zeros(6))
    w = np.array([1.5, -2.5, 245.0, 0.25, -0.5, 0.125])
    inst.set_inputs(w)
    np.testing.assert_array_equal(inst.measured(), np.zeros(6))  # no feedthrough
    inst.slave.doStep(0.0, 1e-3)
    np.testing.assert_array_equal(inst.measured(), w)
    inst.close()


def test_simulate_fmu_records_the_core_trajectory(fmu):
    w = np.array([20.0, 0.0, 245.0, 0.0, 1.0, 0.0])
    start = {"seed": 9, **dict(zip(W_TRUE, w))}
    result = fmpy.simulate_fmu(str(fmu), stop_time=0.05, step_size=1e-3, output_interval=1e-3,
                               start_values=start, output=W_MEAS + ["overload"])
    core = BalanceCore(BalanceParameters.default(), seed=9)
    expected = [core.reset(w).copy()] + [core.step(1e-3, w).copy() for _ in range(len(result) - 1)]
    got = np.column_stack([result[n] for n in W_MEAS])
    np.testing.assert_array_equal(got, np.array(expected))
    assert not result["overload"].any()
