"""FMI 3.0 where it matters: every scalar type, arrays, and the doStep flags.

Two instances of the C test model Types3 are chained (a.<T>_out -> b.<T>_in);
values are chosen at the edges of each type's range.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from cosim import simulate
from cosim.errors import ScenarioError
from cosim.execution import Execution
from cosim.fmi.description import INTEGER_RANGES, load_fmu
from cosim.scenario import load_scenario
from cosim.system import build_system

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="the C test FMUs need gcc")

# value per type: range ends (UInt64/Int64 within 2**53, what a float64 signal carries exactly)
VALUES = {"Float32": 0.1, "Float64": -1.0e300, "Int8": -128, "UInt8": 255, "Int16": -32768, "UInt16": 65535,
          "Int32": -2**31, "UInt32": 2**32 - 1, "Int64": -2**53, "UInt64": 2**53, "Boolean": True}


@pytest.fixture
def types3(cfmu):
    return cfmu("Types3", 3, as_="types.fmu")


def test_every_scalar_type_is_connected_and_set(types3, scenario):
    yaml = {"Float32": "0.1", "Float64": "-1.0e+300", "Boolean": "true"}
    sets = ", ".join(f"{t}_in: {yaml.get(t, v)}" for t, v in VALUES.items())
    connections = "\n".join(f"  - a.{t}_out -> b.{t}_in" for t in VALUES)
    r = simulate(scenario(f"""
experiment: {{start: 0.0, stop: 0.01, step: 0.001}}
components:
  a: {{fmu: types.fmu, parameters: {{{sets}}}}}
  b: {{fmu: types.fmu}}
connections:
{connections}
outputs: ["b.*", "a.Boolean_out"]
events:
  - {{time: 0.005, set: {{a.Boolean_in: false}}}}
"""))
    assert r.summary.status == "completed", r.summary.error
    later = r.results.time > 0.0065
    for t, v in VALUES.items():
        got = r.results[f"b.{t}_out"]
        want = np.float32(v) if t == "Float32" else float(v)
        if t == "Boolean":  # read with the other flags in one call: both values come through
            assert np.all(got[r.results.time < 0.005] == 1.0) and np.all(got[later] == 0.0), got
            assert np.all(r.results["a.Boolean_out"][later] == 0.0)
            continue
        assert np.all(got == want), (t, got[:2], want)


def test_values_that_do_not_fit_their_type_are_refused(types3, scenario):
    path = scenario("""
        experiment: {start: 0.0, stop: 0.01, step: 0.001}
        components:
          a: {fmu: types.fmu, parameters: {UInt8_in: 256, Int8_in: -129, UInt64_in: -1, Int32_in: 1.5}}
          b: {fmu: types.fmu}
        connections:
          - a.Float64_out -> b.Int32_in
          - {from: a.Int16_out, to: b.Int16_in, gain: 2.0}
        events:
          - {time: 0.005, set: {b.UInt16_in: 70000}}
    """)
    with pytest.raises(ScenarioError) as info:
        build_system(load_scenario(path))
    text = str(info.value)
    assert "'UInt8_in' is of type UInt8; 256 is outside its range [0, 255]" in text
    assert "'Int8_in' is of type Int8; -129 is outside its range [-128, 127]" in text
    assert "'UInt64_in' is of type UInt64; -1 is outside its range" in text
    assert "'Int32_in' is of type Int32; 1.5 does not fit" in text
    assert "scenario.yaml:6: connection 'a.Float64_out -> b.Int32_in': a Float64 output cannot drive" in text
    assert "the Int16 input 'b.Int16_in' takes values unchanged" in text
    assert "'b.UInt16_in' is of type UInt16; 70000 is outside its range [0, 65535]" in text
    assert INTEGER_RANGES["UInt64"] == (0, 2**64 - 1)


def test_arrays_are_described_by_element_and_set_as_lists(types3, scenario):
    desc = load_fmu(types3)
    gains = desc.by_name["gains"]
    assert gains.shape == (3,) and gains.start == [1.0, 2.0, 3.0]
    elements = [desc.by_name[f"gains[{i}]"] for i in (1, 2, 3)]
    assert [(e.base, e.element, e.vr, e.start) for e in elements] == [("gains", i, gains.vr, i + 1.0) for i in range(3)]
    assert set(desc.feedthrough("y[2]")) >= {"u", "u[1]", "u[2]", "u[3]"}

    r = simulate(scenario("""
        experiment: {start: 0.0, stop: 0.01, step: 0.001}
        components:
          a: {fmu: types.fmu, parameters: {gains: [2.0, -3.0, 0.5], u: [1.0, 2.0, 4.0], counts: [5, -7]}}
          b: {fmu: types.fmu, parameters: {gains: 10.0}}
          c: {fmu: types.fmu}
        connections:
          - a.y -> b.u
          - {from: "a.y[2:3]", to: "c.u[1:2]", gain: -1.0}
        outputs: [a.count_sum, b.y, "c.y[1:3]"]
    """))
    assert r.summary.status == "completed", r.summary.error
    row = {k: r.results[k][-1] for k in r.results.names}
    assert [row[f"b.y[{i}]"] for i in (1, 2, 3)] == [20.0, -60.0, 20.0]
    assert [row[f"c.y[{i}]"] for i in (1, 2, 3)] == [6.0, -2.0 * 2.0, 0.0]  # c.gains = 1 2 3; c.u = 6 -2 0
    assert row["a.count_sum"] == -2.0


def test_array_mistakes_are_reported(types3, scenario):
    path = scenario("""
        experiment: {start: 0.0, stop: 0.01, step: 0.001}
        components:
          a: {fmu: types.fmu, parameters: {gains: [1.0, 2.0]}}
          b: {fmu: types.fmu}
        connections:
          - a.y -> b.Float64_in
    """)
    with pytest.raises(ScenarioError) as info:
        build_system(load_scenario(path))
    text = str(info.value)
    assert "'gains' is of type Float64; it has 3 elements, 2 values were given" in text
    assert "'a.y' is an array of 3; connect it element-wise" in text


def test_event_handled_inside_do_step_is_counted_not_ignored(types3, scenario):
    system = build_system(load_scenario(scenario("""
        experiment: {start: 0.0, stop: 0.1, step: 0.01}
        components:
          a: {fmu: types.fmu, parameters: {event_every: 3}}
    """)))
    execution = Execution(system)
    assert execution.run().status == "completed"
    slave = execution.slaves["a"]
    assert slave.internal_events == 3  # steps 3, 6, 9 of 10
    assert any("handled an event inside fmi3DoStep" in line for line in slave.log)


def test_terminate_simulation_flag_ends_the_run(types3, scenario):
    r = simulate(scenario("""
        experiment: {start: 0.0, stop: 1.0, step: 0.01}
        components:
          a: {fmu: types.fmu, parameters: {terminate_at: 0.25}}
    """))
    assert r.summary.status == "terminated"
    assert r.summary.end_time == pytest.approx(0.25)
    assert r.results["a.steps"][-1] == 25
