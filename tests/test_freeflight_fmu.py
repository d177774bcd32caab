"""The free-flight FMU: no feedthrough, same trajectory as the core, rollback of its state."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from components.aero.core import AeroCore, FlowConditions
from components.freeflight.core import STANDARD_GRAVITY, FreeFlightCore, basic_finner_mass_properties
from components.freeflight.freeflight_fmu import StoreFreeFlight

DEG = math.pi / 180.0
SLAVE_FILE = Path(__file__).resolve().parents[1] / "components" / "freeflight" / "freeflight_fmu.py"
CASE2_POSE = [0.0, 1.75, 2.0, 0.0, -5 * DEG, 0.0]  # thesis Table 5.1, Case 2: 1 kg at M = 0.1
OUTPUTS = [f"pose[{i}]" for i in range(1, 7)] + [f"vel[{i}]" for i in range(1, 7)]


def case2_slave() -> tuple[StoreFreeFlight, dict[str, int]]:
    slave = StoreFreeFlight(instance_name="case2")
    vr = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_real([vr[f"pose0[{i}]"] for i in range(1, 7)] + [vr["mass"], vr["mach"]], CASE2_POSE + [1.0, 0.1])
    slave.exit_initialization_mode()
    return slave, vr


def test_interface_has_no_inputs_and_no_feedthrough():
    slave = StoreFreeFlight(instance_name="interface")
    causalities = {v.causality.name for v in slave.vars.values()}
    outputs = {v.name for v in slave.vars.values() if v.causality.name == "output"}
    assert "input" not in causalities
    assert set(StoreFreeFlight.dependencies) == outputs
    assert all(sources == [] for sources in StoreFreeFlight.dependencies.values())
    reals = {v.name for v in slave.vars.values() if type(v).__name__ == "Real"}
    assert reals <= set(StoreFreeFlight.units)


def test_slave_reproduces_the_core_trajectory():
    slave, vr = case2_slave()
    core = FreeFlightCore(basic_finner_mass_properties(1.0), aero=AeroCore(flow=FlowConditions(mach=0.1)))
    core.reset(CASE2_POSE, np.zeros(6))
    for k in range(100):
        slave.do_step(k * 1e-3, 1e-3)
        core.step(1e-3)
    got = slave.get_real([vr[n] for n in OUTPUTS])
    np.testing.assert_array_equal(got, np.concatenate([core.pose, core.velocity]))
    assert got[2] < CASE2_POSE[2] and got[0] > 0.0  # falls and is blown downstream


def test_slave_flies_through_the_tables_interpolated_as_asked():
    """Case 3's start (M 0.2, pitch 30 deg, yaw -20 deg): the free flight with PCHIP tables is the
    core's with PCHIP tables, and not the one with linear tables."""
    from components.aero.tables import CoefficientTable

    pose = [0.0, 2.0, 0.75, -20 * DEG, 30 * DEG, 0.0]
    slave = StoreFreeFlight(instance_name="pchip")
    vr = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_real([vr[f"pose0[{i}]"] for i in range(1, 7)] + [vr["mach"]], pose + [0.2])
    slave.set_string([vr["interpolation"]], ["pchip"])
    slave.exit_initialization_mode()
    mass = basic_finner_mass_properties(5.0)
    cores = {kind: FreeFlightCore(mass, aero=AeroCore(CoefficientTable.from_csv(interpolation=kind),
                                                        flow=FlowConditions(mach=0.2)))
             for kind in ("pchip", "linear")}
    for core in cores.values():
        core.reset(pose, np.zeros(6))
    for k in range(60):
        slave.do_step(k * 1e-3, 1e-3)
        for core in cores.values():
            core.step(1e-3)
    got = np.array(slave.get_real([vr[n] for n in OUTPUTS]))
    np.testing.assert_array_equal(got, np.concatenate([cores["pchip"].pose, cores["pchip"].velocity]))
    assert np.abs(got[:6] - cores["linear"].pose).max() > 1e-6


def test_fmu_state_rollback_replays_bit_for_bit():
    slave, vr = case2_slave()
    for k in range(20):
        slave.do_step(k * 1e-3, 1e-3)
    saved = slave._fmu_state_from_bytes(slave._fmu_state_to_bytes(slave._get_fmu_state()))
    for k in range(20, 40):
        slave.do_step(k * 1e-3, 1e-3)
    first = slave.get_real([vr[n] for n in OUTPUTS])
    slave._set_fmu_state(saved)
    for k in range(20, 40):
        slave.do_step(k * 1e-3, 1e-3)
    assert slave.get_real([vr[n] for n in OUTPUTS]) == first


@pytest.fixture(scope="module")
def built_fmu(tmp_path_factory) -> Path:
    from pythonfmu.builder import FmuBuilder
    saved = list(sys.path)
    try:
        return FmuBuilder.build_FMU(SLAVE_FILE, dest=tmp_path_factory.mktemp("fmu"))
    finally:
        sys.path[:] = saved


def test_built_fmu_falls_ballistically_without_aero(built_fmu):
    from fmpy import simulate_fmu
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(built_fmu)) == []
    result = simulate_fmu(str(built_fmu), stop_time=0.5, output_interval=1e-3,
                          start_values={"pose0[3]": 2.0, "vel0[1]": 0.3, "enable_aero": False},
                          output=["pose[1]", "pose[3]", "vel[3]"])
    t = result["time"]
    np.testing.assert_allclose(result["pose[3]"], 2.0 - 0.5 * STANDARD_GRAVITY * t ** 2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["pose[1]"], 0.3 * t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["vel[3]"], -STANDARD_GRAVITY * t, rtol=0, atol=1e-9)
