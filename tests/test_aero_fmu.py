"""The aerodynamic FMU: declared interface, set-then-get outputs, agreement with AeroCore."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from pythonfmu import Fmi2Causality, String

from components.aero.aero_fmu import MssAero
from components.aero.core import AeroCore, FlowConditions

DEG = math.pi / 180.0
SLAVE_FILE = Path(__file__).resolve().parents[1] / "components" / "aero" / "aero_fmu.py"
POSE = [0.2, 1.5, 0.75, -20 * DEG, 30 * DEG, 10 * DEG]
VEL = [0.5, -0.3, -2.0, 0.1, 0.2, 0.3]


def variables_by_causality(slave) -> dict[str, list[str]]:
    grouped: dict[str, list[str]] = {}
    for var in slave.vars.values():
        grouped.setdefault(var.causality.name, []).append(var.name)
    return grouped


def expected_outputs(mach: float, link3_length: float) -> dict[str, float]:
    core = AeroCore(flow=FlowConditions(mach=mach))
    data = core.compute_pose(POSE, VEL)
    f3, f4 = core.link_drag(POSE[3], POSE[4], link3_length)
    out = {f"f_store[{i + 1}]": data.wrench[i] for i in range(6)}
    out.update({f"f_link3[{i + 1}]": f3[i] for i in range(3)})
    out.update({f"f_link4[{i + 1}]": f4[i] for i in range(3)})
    out.update(alpha=data.alpha, beta=data.beta, dynamic_pressure=data.dynamic_pressure)
    return out


def test_interface_declares_dependencies_and_units():
    slave = MssAero(instance_name="interface")
    names = variables_by_causality(slave)
    assert set(MssAero.dependencies) == set(names["output"])
    inputs = set(names["input"])
    assert inputs == {f"{b}[{i}]" for b in ("pose", "vel", "q") for i in range(1, 7)}
    for output, sources in MssAero.dependencies.items():
        assert set(sources) <= inputs, output
    real_names = {v.name for v in slave.vars.values() if type(v).__name__ == "Real"}
    assert real_names <= set(MssAero.units)
    assert all(not isinstance(v, String) or v.causality == Fmi2Causality.parameter for v in slave.vars.values())


def test_slave_outputs_follow_inputs_without_a_step():
    slave = MssAero(instance_name="direct")
    vr = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_real([vr["mach"], vr["link3_length_offset"]], [0.2, 0.25])
    slave.exit_initialization_mode()
    names = [f"pose[{i}]" for i in range(1, 7)] + [f"vel[{i}]" for i in range(1, 7)] + ["q[3]"]
    slave.set_real([vr[n] for n in names], POSE + VEL + [0.5])
    expected = expected_outputs(0.2, 0.75)
    got = dict(zip(expected, slave.get_real([vr[n] for n in expected])))
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-14, abs=1e-14), name
    assert slave.get_boolean([vr["out_of_table"]]) == [False]
    slave.set_real([vr["pose[5]"]], [45 * DEG])  # beyond alpha = 40 deg
    assert slave.get_boolean([vr["out_of_table"]]) == [True]
    assert slave.get_real([vr["alpha"]])[0] > 40 * DEG


def test_slave_interpolates_the_tables_as_asked():
    from components.aero.tables import CoefficientTable

    slave = MssAero(instance_name="pchip")
    vr = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_real([vr["mach"]], [0.2])
    slave.set_string([vr["interpolation"]], ["pchip"])
    slave.exit_initialization_mode()
    names = [f"pose[{i}]" for i in range(1, 7)] + [f"vel[{i}]" for i in range(1, 7)]
    slave.set_real([vr[n] for n in names], POSE + VEL)
    got = slave.get_real([vr[f"f_store[{i}]"] for i in range(1, 7)])
    core = AeroCore(CoefficientTable.from_csv(interpolation="pchip"), flow=FlowConditions(mach=0.2))
    np.testing.assert_allclose(got, core.compute_pose(POSE, VEL).wrench, rtol=1e-14, atol=1e-14)
    linear = AeroCore(flow=FlowConditions(mach=0.2)).compute_pose(POSE, VEL).wrench
    assert np.abs(np.array(got) - linear).max() > 1e-3


@pytest.fixture(scope="module")
def built_fmu(tmp_path_factory) -> Path:
    from pythonfmu.builder import FmuBuilder
    saved = list(sys.path)
    try:
        return FmuBuilder.build_FMU(SLAVE_FILE, dest=tmp_path_factory.mktemp("fmu"))
    finally:
        sys.path[:] = saved


def test_built_fmu_validates_and_matches_the_core(built_fmu):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(built_fmu)) == []
    description = read_model_description(str(built_fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(built_fmu)),
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="aero")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vr["mach"]], [0.2])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        names = [f"pose[{i}]" for i in range(1, 7)] + [f"vel[{i}]" for i in range(1, 7)] + ["q[3]"]
        fmu.setReal([vr[n] for n in names], POSE + VEL + [0.75])
        expected = expected_outputs(0.2, 0.75)
        got = fmu.getReal([vr[n] for n in expected])
        np.testing.assert_allclose(got, list(expected.values()), rtol=1e-14, atol=1e-14)
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)  # raises on a bad status
        fmu.terminate()
    finally:
        fmu.freeInstance()
