"""Scenario parsing: strict schema, every problem at once, with lines."""

import pytest

from cosim.errors import ScenarioError
from cosim.scenario import parse_scenario


def problems(text: str) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text.lstrip("\n"))
    return [str(p) for p in info.value.problems]


GOOD = """
experiment: {start: 0.0, stop: 1.0, step: 0.001, algorithm: jacobi}
components:
  a: {fmu: a.fmu, step: 0.003, parameters: {k: 2.5, flag: true, q0: [1, 2, 3]}}
  b: {fmu: ../b.fmu}
connections:
  - a.y -> b.u
  - a.q[1:3] -> b.q[4:6]
outputs: [a.y, "b.*"]
events:
  - {time: 0.5, set: {a.k: 3.0}}
results: {every: 10, mat: true}
"""


def test_exponents_without_a_decimal_point_are_numbers():
    """YAML 1.1 reads 1e-3 as a string; scenario files read it as YAML 1.2 does, a number."""
    from cosim.linear.variants import parse_parameter_overrides
    from cosim.scenario import yaml_scalar

    s = parse_scenario("experiment: {start: 0, stop: 1e-1, step: 1e-3}\n"
                       "components:\n  a: {fmu: a.fmu, parameters: {k: -5E+2, q0: [2e-4, 1.5e3], name: e5}}\n")
    assert s.experiment.step == 1e-3 and s.experiment.n_steps == 100
    assert s.components["a"].parameters == {"k": -500.0, "q0": [2e-4, 1500.0], "name": "e5"}
    assert yaml_scalar("5e-4") == 5e-4 and yaml_scalar("true") is True and yaml_scalar("abc") == "abc"
    assert parse_parameter_overrides(["b.average_over=5e-4"]) == {"b": {"average_over": 5e-4}}


def test_good_scenario_parses_completely():
    s = parse_scenario(GOOD.lstrip("\n"))
    assert s.experiment.algorithm == "jacobi"
    assert s.experiment.n_steps == 1000
    assert s.components["a"].step == 0.003
    assert s.components["a"].parameters == {"k": 2.5, "flag": True, "q0": [1, 2, 3]}
    assert [c.src + ">" + c.dst for c in s.connections] == [
        "a.y>b.u", "a.q[1]>b.q[4]", "a.q[2]>b.q[5]", "a.q[3]>b.q[6]"]
    assert s.connections[1].line == 7
    assert s.results.every == 10 and s.results.mat
    assert s.events[0].sets == (("a", "k", 3.0),)


def test_all_problems_reported_with_lines():
    text = """
experiment: {start: 0, stop: 1, step: 0.1, foo: 1}
components:
  a: {fmu: x.fmu, step: 0.25}
  b: {fmu: y.fmu, parameters: {k: .nan}}
  c: {}
  2bad: {fmu: z.fmu}
connections:
  - a.y[1:3] -> b.u[1:2]
  - nonsense
  - a.y -> b
extra: 1
events:
  - {time: 0.05, set: {a.k: 1}}
  - {time: 3.0, set: {a.k: 1}}
"""
    msgs = problems(text)
    expected = [
        ("<scenario>:1:", "unknown key 'foo' in experiment"),
        ("<scenario>:3:", "step 0.25 s is not an integer multiple of the base step 0.1 s"),
        ("<scenario>:4:", "parameter 'b.k' must be finite"),
        ("<scenario>:5:", "component 'c': missing 'fmu'"),
        ("<scenario>:6:", "component name '2bad' must be an identifier"),
        ("<scenario>:8:", "3 source elements but 2 destination elements"),
        ("<scenario>:9:", "a connection is written 'a.y -> b.u'"),
        ("<scenario>:10:", "malformed connection 'a.y -> b'"),
        ("<scenario>:11:", "unknown key 'extra' in the scenario"),
        ("<scenario>:13:", "event time 0.05 s is not on the base step grid"),
        ("<scenario>:14:", "event time 3 s is outside the experiment"),
    ]
    for where, what in expected:
        assert any(m.startswith(where) and what in m for m in msgs), (where, what, msgs)
    assert len(msgs) == len(expected)


def test_duplicate_keys_are_errors():
    msgs = problems("experiment: {stop: 1, step: 0.1}\ncomponents:\n  a: {fmu: a.fmu}\n  a: {fmu: b.fmu}\n")
    assert msgs == ["<scenario>:4: duplicate key 'a' (first at line 3)"]


@pytest.mark.parametrize("text, message", [
    ("", "the scenario is empty"),
    ("[1, 2]", "the scenario must be a mapping"),
    ("experiment: {stop: 1, step: 0.1}\ncomponents: {a: {fmu: a.fmu}\n", "YAML syntax error"),
    ("!!python/object/apply:os.system ['true']", "refused YAML"),
    ("components: {a: {fmu: a.fmu}}", "missing 'experiment'"),
    ("experiment: {stop: 1}\ncomponents: {a: {fmu: a.fmu}}", "experiment: missing 'step'"),
    ("experiment: {stop: 1, step: -0.1}\ncomponents: {a: {fmu: a.fmu}}", "experiment.step must be positive"),
    ("experiment: {stop: 1, step: .inf}\ncomponents: {a: {fmu: a.fmu}}", "experiment.step must be finite"),
    ("experiment: {stop: 0, step: 0.1}\ncomponents: {a: {fmu: a.fmu}}", "must be after start"),
    ("experiment: {stop: 1, step: 0.3}\ncomponents: {a: {fmu: a.fmu}}", "not a whole number of steps"),
    ("experiment: {stop: 1, step: 1.0e-12}\ncomponents: {a: {fmu: a.fmu}}", "below the 1 ns time resolution"),
    ("experiment: {stop: 1, step: '0.1'}\ncomponents: {a: {fmu: a.fmu}}", "experiment.step must be a number"),
    ("experiment: {stop: 1, step: 0.1, algorithm: newton}\ncomponents: {a: {fmu: a.fmu}}", "must be one of"),
    ("experiment: {stop: 1, step: 0.1}\ncomponents: {}", "the scenario has no components"),
    ("experiment: {stop: 1, step: 0.1}\ncomponents: {a: {fmu: a.fmu, parameters: {k: {x: 1}}}}", "must be a number, boolean, string or list"),
    ("experiment: {stop: 1, step: 0.1}\ncomponents: {a: {fmu: a.fmu}}\nconnections: a.y -> b.u", "connections must be a list"),
    ("experiment: {stop: 1, step: 0.1}\ncomponents: {a: {fmu: a.fmu}}\nresults: {every: 0}", "results.every must be a positive integer"),
    ("experiment: {stop: 1, step: 0.1}\ncomponents: {a: {fmu: a.fmu}}\nevents: [{set: {a.k: 1}}]", "event: missing 'time'"),
    ("experiment: {stop: 1, step: 0.1}\ncomponents: {a: {fmu: a.fmu}}\noutputs: a.y", "outputs must be a list"),
])
def test_bad_scenarios(text, message):
    msgs = problems(text)
    assert any(message in m for m in msgs), msgs


def test_alias_bomb_is_refused():
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i-1}"] * 10) + "]")
    msgs = problems("\n".join(lines))
    assert any("too large" in m for m in msgs)
