"""Linearised stability and loop-margin analysis of a wired scenario.

The Python API::

    from cosim.linear import linearize, margins_at
    lin = linearize("scenario.yaml", at=2.0)        # run to t = 2 s, linearise there
    lin.verdict, lin.poles                           # as scheduled (discrete time)
    lin.continuous_verdict, lin.continuous           # continuous time (python-control)
    report = margins_at(lin, ["ctrl.u -> plant.u"])  # loop broken at a connection
    print(report.table()); report.plot("out")

Modules: :mod:`~cosim.linear.operating` (run to the operating point),
:mod:`~cosim.linear.components` (per-component models),
:mod:`~cosim.linear.realization` (identification, conversions),
:mod:`~cosim.linear.hooks` (analytic models by FMU model name),
:mod:`~cosim.linear.derivatives` (model-exchange FMUs from their state derivatives),
:mod:`~cosim.linear.discrete` (the co-simulation schedule),
:mod:`~cosim.linear.system` (wiring), :mod:`~cosim.linear.margins`,
:mod:`~cosim.linear.plots`, :mod:`~cosim.linear.variants` (other steps and
parameter values), :mod:`~cosim.linear.stability` (verdicts),
:mod:`~cosim.linear.cli`.

Names are imported on first use, so that the ``cosim`` command does not load
python-control unless it runs one of these commands.
"""

from __future__ import annotations

import importlib

__all__ = [
    "linearize", "LinearizedSystem", "continuous_closed_loop", "resolve_breaks",
    "margins_at", "loop_margins", "disk_margin", "LoopMargins", "DiskMargin", "MarginReport",
    "ComponentModel", "Perturbation", "linearize_component",
    "ScheduledModel", "schedule", "Verdict",
    "AnalyticModel", "HookContext", "register_hook", "unregister_hook",
    "StateDerivativeModel", "state_derivative_model",
    "OperatingPoint", "LinearizationError", "UnknownConnectionError", "with_steps", "with_parameters",
]

_WHERE = {
    "linearize": "system", "LinearizedSystem": "system", "continuous_closed_loop": "system",
    "resolve_breaks": "system",
    "margins_at": "margins", "loop_margins": "margins", "disk_margin": "margins", "LoopMargins": "margins",
    "DiskMargin": "margins", "MarginReport": "margins",
    "ComponentModel": "components", "Perturbation": "components", "linearize_component": "components",
    "ScheduledModel": "discrete", "schedule": "discrete", "Verdict": "stability",
    "AnalyticModel": "hooks", "HookContext": "hooks", "register_hook": "hooks", "unregister_hook": "hooks",
    "StateDerivativeModel": "derivatives", "state_derivative_model": "derivatives",
    "OperatingPoint": "operating", "LinearizationError": "errors", "UnknownConnectionError": "errors",
    "with_steps": "variants", "with_parameters": "variants",
}


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
