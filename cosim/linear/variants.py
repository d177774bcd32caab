"""Variants of a scenario for analysis: other step sizes, other parameter values.

:func:`with_steps` returns a copy of a scenario whose base step and component
steps are replaced, checked the way the scenario loader checks them (every
step a whole multiple of the base step, the stop time on the grid), so that
the same wiring can be linearised at 1 kHz, 500 Hz, ... without editing files.
:func:`with_parameters` replaces parameter values, e.g. to switch a sensor's
noise and quantisation off, which a linearisation cannot see through.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Mapping

from ..errors import ScenarioError
from ..scenario import Scenario, yaml_scalar
from ..time import to_ns

__all__ = ["with_steps", "parse_step_overrides", "with_parameters", "parse_parameter_overrides"]


def parse_step_overrides(texts: list[str] | tuple[str, ...]) -> dict[str, float]:
    """``["ctrl=0.002", ...]`` -> ``{"ctrl": 0.002}``.

    Raises
    ------
    ScenarioError
        For a text that is not ``NAME=SECONDS`` with a positive number.
    """
    out: dict[str, float] = {}
    for text in texts:
        name, sep, value = text.partition("=")
        try:
            seconds = float(value)
        except ValueError:
            seconds = float("nan")
        if not sep or not name.strip() or not seconds > 0:
            raise ScenarioError(f"--step '{text}': write COMPONENT=SECONDS with a positive step")
        out[name.strip()] = seconds
    return out


def with_steps(scenario: Scenario, base: float | None = None, steps: Mapping[str, float] | None = None) -> Scenario:
    """A copy of ``scenario`` with a new base step and/or new component steps.

    Parameters
    ----------
    scenario : Scenario
        The parsed scenario.
    base : float, optional
        New base (macro) step, s.
    steps : mapping of str to float, optional
        New steps of components, s (each a whole multiple of the base step).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Naming every unknown component and every step off the grid.
    """
    steps = dict(steps or {})
    exp = scenario.experiment
    if base is not None:
        exp = replace(exp, step=float(base))
    problems = []
    unknown = [n for n in steps if n not in scenario.components]
    if unknown:
        problems.append(f"--step: no component {', '.join(repr(n) for n in unknown)} in the scenario")
    base_ns = exp.step_ns
    if base_ns <= 0:
        problems.append(f"--base-step {exp.step:g} is not positive")
    components = {}
    for name, spec in scenario.components.items():
        step = steps.get(name, spec.step)
        if step is not None and base_ns > 0 and (to_ns(step) <= 0 or to_ns(step) % base_ns):
            problems.append(f"component '{name}': step {step:g} s is not a whole multiple of the base step "
                            f"{exp.step:g} s")
        components[name] = replace(spec, step=step) if name in steps else spec
    if base_ns > 0 and (exp.stop_ns - exp.start_ns) % base_ns:
        problems.append(f"the stop time {exp.stop:g} s is not on the grid of the base step {exp.step:g} s")
    if problems:
        raise ScenarioError("; ".join(problems), scenario.file)
    return replace(scenario, experiment=exp, components=components)


def parse_parameter_overrides(texts: list[str] | tuple[str, ...]) -> dict[str, dict[str, object]]:
    """``["balance.noise_std=0", ...]`` -> ``{"balance": {"noise_std": 0.0}}``.

    Values are read as YAML scalars (numbers, ``true``/``false``, strings).

    Raises
    ------
    ScenarioError
        For a text that is not ``COMPONENT.PARAMETER=VALUE``.
    """
    out: dict[str, dict[str, object]] = {}
    for text in texts:
        target, sep, value = text.partition("=")
        comp, dot, name = target.strip().partition(".")
        if not sep or not dot or not comp or not name or not value.strip():
            raise ScenarioError(f"--set '{text}': write COMPONENT.PARAMETER=VALUE")
        out.setdefault(comp, {})[name.strip()] = yaml_scalar(value)
    return out


def with_parameters(scenario: Scenario, values: Mapping[str, Mapping[str, object]]) -> Scenario:
    """A copy of ``scenario`` with parameter (or start) values replaced or added.

    A scalar given for an array parameter sets every element, as in a
    scenario file; the names are checked when the system is built.

    Raises
    ------
    ScenarioError
        Naming the unknown components.
    """
    unknown = [c for c in values if c not in scenario.components]
    if unknown:
        raise ScenarioError(f"--set: no component {', '.join(repr(c) for c in unknown)} in the scenario",
                            scenario.file)
    components = dict(scenario.components)
    for comp, params in values.items():
        spec = components[comp]
        components[comp] = replace(spec, parameters={**spec.parameters, **params})
    return replace(scenario, components=components)
