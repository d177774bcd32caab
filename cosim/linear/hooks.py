"""Analytic linearisation hooks, registered by FMU model name.

Where we own a component's physics, its core can give the linear model
directly instead of the finite-difference identification of the FMU.  A hook
is a function ``hook(context) -> AnalyticModel`` registered for the
``modelName`` of the FMU; it receives the operating point (inputs, outputs,
parameter values, a reader for any variable of the live FMU) and returns the
matrices in continuous time (``dt = 0``) or sampled at the component's step.
Hooks are optional: a component without one is identified.

A package that ships FMUs can declare its hook modules as entry points of
the group ``cosim.linear_hooks`` (``[project.entry-points."cosim.linear_hooks"]``
in its ``pyproject.toml``); :func:`installed_hook_modules` lists them and
:func:`cosim.linear.linearize` imports them, so that its FMUs are linearised
analytically wherever they are used without ``--hooks``.

Examples
--------
>>> import numpy as np
>>> from cosim.linear.hooks import AnalyticModel, register_hook
>>> def lag(ctx):
...     a, b, c = (ctx.read(n) for n in ("a", "b", "c"))
...     return AnalyticModel([[a]], [[b]], [[0.0], [c]], [[0.0], [0.0]],
...                          inputs=("u",), outputs=("x", "y"))
>>> register_hook("Lag_fmi2", lag)
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from .errors import LinearizationError

__all__ = ["AnalyticModel", "HookContext", "Hook", "register_hook", "unregister_hook", "hook_for", "load_hook_modules",
           "installed_hook_modules", "ENTRY_POINT_GROUP"]


@dataclass(frozen=True)
class HookContext:
    """What a hook knows of the operating point.

    Attributes
    ----------
    component : str
        Component name in the scenario.
    model_name : str
        The FMU's ``modelName``.
    time : float
        Time of the component's next step, s.
    step : float
        The component's communication step, s.
    inputs, outputs : mapping of str to float
        Real input and output values at the operating point (SI units of the FMU).
    parameters : mapping of str to Any
        Values the scenario sets (parameters and start values).
    read : callable
        ``read(name)`` returns the current value of any variable of the FMU.
    serialized_state : bytes or None
        The FMU's state at the operating point, serialized by the FMU itself
        (``fmi2SerializeFMUstate``), when it can serialize its state; a hook
        that knows the format (its own FMU's) can rebuild the model from it.
    """

    component: str
    model_name: str
    time: float
    step: float
    inputs: Mapping[str, float]
    outputs: Mapping[str, float]
    parameters: Mapping[str, Any]
    read: Callable[[str], Any] = field(repr=False)
    serialized_state: bytes | None = field(default=None, repr=False)


@dataclass(frozen=True)
class AnalyticModel:
    """A linear model of a component: ``x' = A x + B u``, ``y = C x + D u``.

    Parameters
    ----------
    A, B, C, D : array_like
        Matrices in SI units of the FMU's variables.
    inputs, outputs : tuple of str
        FMU variable names of the columns of ``B, D`` and the rows of
        ``C, D``.  Every real output the analysis asks for (those read by
        connections) must be listed; a real input left out has no effect.
    dt : float
        0 for continuous time; the component's step (s) for a sampled model
        (``x_{k+1} = A x_k + B u_k`` with ``u`` held over the step).
    """

    A: Any
    B: Any
    C: Any
    D: Any
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    dt: float = 0.0

    def matrices(self, inputs: list[str], outputs: list[str]) -> tuple[np.ndarray, ...]:
        """The matrices with columns in ``inputs`` order and rows in ``outputs`` order.

        Outputs of the model that are not asked for are left out.

        Raises
        ------
        LinearizationError
            If an input is unknown, or an output asked for is missing.
        """
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        n = 0 if A.size == 0 else A.shape[0]
        A = A.reshape(n, n)
        B = np.asarray(self.B, dtype=float).reshape(n, len(self.inputs))
        C = np.asarray(self.C, dtype=float).reshape(len(self.outputs), n)
        D = np.asarray(self.D, dtype=float).reshape(len(self.outputs), len(self.inputs))
        unknown = [u for u in self.inputs if u not in inputs]
        if unknown:
            raise LinearizationError(f"the analytic model names inputs that are not real inputs of the FMU: "
                                     f"{', '.join(unknown)}")
        missing = [y for y in outputs if y not in self.outputs]
        if missing:
            raise LinearizationError(f"the analytic model lacks the outputs {', '.join(missing)}")
        Bf = np.zeros((n, len(inputs)))
        Df = np.zeros((len(outputs), len(inputs)))
        rows = [self.outputs.index(y) for y in outputs]
        for j, name in enumerate(self.inputs):
            Bf[:, inputs.index(name)] = B[:, j]
            Df[:, inputs.index(name)] = D[rows, j]
        return A, Bf, C[rows, :], Df


Hook = Callable[[HookContext], AnalyticModel]

_HOOKS: dict[str, Hook] = {}

ENTRY_POINT_GROUP = "cosim.linear_hooks"
"""Entry-point group under which installed packages declare their hook modules."""


def register_hook(model_name: str, hook: Hook) -> None:
    """Use ``hook`` to linearise every component whose FMU has this ``modelName``."""
    _HOOKS[model_name] = hook


def unregister_hook(model_name: str) -> None:
    """Forget the hook of a model name (no error if there is none)."""
    _HOOKS.pop(model_name, None)


def hook_for(model_name: str) -> Hook | None:
    """The hook registered for a model name, if any."""
    return _HOOKS.get(model_name)


def load_hook_modules(modules: list[str] | tuple[str, ...]) -> None:
    """Import modules that register hooks when imported.

    Raises
    ------
    LinearizationError
        If a module cannot be imported.
    """
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise LinearizationError(f"hook module '{name}' cannot be imported: {exc}") from None


def installed_hook_modules() -> list[str]:
    """Hook modules declared by installed packages (entry-point group :data:`ENTRY_POINT_GROUP`).

    Returns
    -------
    list of str
        Module names, sorted by entry-point name.
    """
    from importlib.metadata import entry_points

    return [ep.value.split(":")[0] for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name)]
