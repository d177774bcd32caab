"""Exact step maps of our pythonfmu FMUs, through their own Python code in process.

The linear analysis identifies a black-box FMU from input pulses
(:mod:`cosim.linear.components`); the identification sees the FMU only
through its outputs over a finite horizon, which leaves slow or lightly
damped internal modes (a controller's filters and sensor model) to the
eigensystem realization.  Our FMUs are Python classes whose whole state is
in their serialized FMU state (:class:`~components.common.fmu_state.CoreStateMixin`),
so their step map can be taken directly: the class is instantiated in this
process, given the state the live FMU serialized at the operating point, and
each real number of its core state and each real input is perturbed in turn
(central differences) over one step.  That gives, at the component's step
``h``,

    x_{k+1} = A x_k + B u_k,    y_k = C x_k + D u_k,

with ``x`` every real number of the core state, ``u`` the real inputs and
``y`` the real outputs read at the communication point; the parts the inputs
do not move or the outputs do not see (constants, counters, caches) are
removed by the structure of the matrices.  The model is a hook of
:mod:`cosim.linear.hooks`: the identification still runs as its check.

Perturbations are ``relative * max(|value|, 1)`` in SI units: small enough
to stay under the thresholds inside a component (a joint counted at rest
below 1e-5 rad/s), large enough for the rounding of efforts of 1e3 N m.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any, Callable

import numpy as np

from cosim.linear.errors import LinearizationError
from cosim.linear.hooks import AnalyticModel, HookContext, register_hook

from .fmu_state import _KEY, state_from_bytes

__all__ = ["StateVector", "step_map_model", "register_core_hook"]

RELATIVE = 1e-7
"""Perturbation of each state entry and input, relative to ``max(|value|, 1)``."""


class StateVector:
    """The real numbers of a nested state (dicts, lists, tuples, dataclasses, float arrays) as one vector.

    Booleans, integers, strings and ``None`` are left alone: they are modes
    and flags, not states a small perturbation moves.

    Parameters
    ----------
    template : object
        A state of the shape all later states have.
    """

    def __init__(self, template: Any):
        self.template = template
        self._slots: list[tuple[tuple, int | None]] = []
        self._walk(template, ())

    def _walk(self, obj: Any, path: tuple) -> None:
        if isinstance(obj, np.ndarray):
            if np.issubdtype(obj.dtype, np.floating):
                self._slots.extend((path, i) for i in range(obj.size))
        elif isinstance(obj, float):
            self._slots.append((path, None))
        elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            for f in dataclasses.fields(obj):
                self._walk(getattr(obj, f.name), path + (f.name,))
        elif isinstance(obj, dict):
            for key, value in obj.items():
                self._walk(value, path + (key,))
        elif isinstance(obj, (list, tuple)):
            for i, value in enumerate(obj):
                self._walk(value, path + (i,))

    def __len__(self) -> int:
        return len(self._slots)

    @staticmethod
    def _get(obj: Any, path: tuple) -> Any:
        for key in path:
            obj = getattr(obj, key) if dataclasses.is_dataclass(obj) and not isinstance(obj, type) else obj[key]
        return obj

    def values(self, state: Any) -> np.ndarray:
        """The vector of a state shaped like the template."""
        out = np.empty(len(self._slots))
        for j, (path, index) in enumerate(self._slots):
            leaf = self._get(state, path)
            out[j] = leaf if index is None else leaf.flat[index]
        return out

    def state(self, x: np.ndarray) -> Any:
        """A copy of the template holding the vector ``x``."""
        out = _thaw(copy.deepcopy(self.template))
        for value, (path, index) in zip(x.tolist(), self._slots):
            if index is None:
                self._get(out, path[:-1])[path[-1]] = value
            else:
                self._get(out, path).flat[index] = value
        return _freeze(out, self.template)


def _thaw(obj: Any) -> Any:
    """Tuples as lists and dataclasses as dicts, so that their items can be replaced."""
    if isinstance(obj, (tuple, list)):
        return [_thaw(x) for x in obj]
    if isinstance(obj, dict):
        return {k: _thaw(v) for k, v in obj.items()}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _thaw(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    return obj


def _freeze(obj: Any, like: Any) -> Any:
    """Lists back to tuples and dicts back to dataclasses where the template has them."""
    if isinstance(like, tuple):
        return tuple(_freeze(x, y) for x, y in zip(obj, like))
    if isinstance(like, list):
        return [_freeze(x, y) for x, y in zip(obj, like)]
    if isinstance(like, dict):
        return {k: _freeze(obj[k], like[k]) for k in like}
    if dataclasses.is_dataclass(like) and not isinstance(like, type):
        return dataclasses.replace(like, **{f.name: _freeze(obj[f.name], getattr(like, f.name))
                                            for f in dataclasses.fields(like) if f.init})
    return obj


class _Replica:
    """An in-process instance of a slave class, set to a serialized FMU state."""

    def __init__(self, slave_class: type, ctx: HookContext):
        if ctx.serialized_state is None:
            raise LinearizationError(f"component '{ctx.component}': its FMU did not serialize its state "
                                     f"(canSerializeFMUstate), which the in-process model needs")
        self.ctx = ctx
        self.saved = state_from_bytes(ctx.serialized_state)
        slave = slave_class(instance_name=f"{ctx.component} (linearisation)", resources=None)
        self.by_name = {v.name: v for v in slave.vars.values()}
        slave._set_fmu_state(self.saved)
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        if slave._save_core() is None:  # a core built at the first step: build it, then restore
            slave.do_step(ctx.time, ctx.step)
        self.slave = slave
        self.restore(None)
        self.vector = StateVector(self.saved[_KEY])

    def restore(self, core_state: Any | None) -> None:
        state = dict(self.saved)
        if core_state is not None:
            state[_KEY] = core_state
        self.slave._set_fmu_state(state)

    def set_inputs(self, names: list[str], u: np.ndarray) -> None:
        for name, value in zip(names, u.tolist()):
            self.by_name[name].setter(value)

    def outputs(self, names: list[str]) -> np.ndarray:
        return np.array([float(self.by_name[n].getter()) for n in names])

    def step(self) -> None:
        if not self.slave.do_step(self.ctx.time, self.ctx.step):
            raise LinearizationError(f"component '{self.ctx.component}': a perturbed step failed at "
                                     f"t = {self.ctx.time:g} s")

    def core(self) -> Any:
        return self.slave._save_core()


def step_map_model(slave_class: type, ctx: HookContext, relative: float = RELATIVE) -> AnalyticModel:
    """The exact step map of a pythonfmu FMU of ``slave_class`` at the operating point of ``ctx``.

    Parameters
    ----------
    slave_class : type
        The FMU's ``Fmi2Slave`` subclass (with :class:`~components.common.fmu_state.CoreStateMixin`).
    ctx : HookContext
        The operating point, with the FMU's serialized state.
    relative : float
        Perturbation relative to ``max(|value|, 1)`` (SI units).

    Returns
    -------
    AnalyticModel
        Sampled at the component's step, minimal.

    Raises
    ------
    LinearizationError
        If the FMU gave no serialized state or a perturbed step fails.
    """
    rep = _Replica(slave_class, ctx)
    inputs, outputs = list(ctx.inputs), list(ctx.outputs)
    u0 = np.array([float(ctx.inputs[n]) for n in inputs])
    x0 = rep.vector.values(rep.saved[_KEY])

    def run(x: np.ndarray, u: np.ndarray, step: bool) -> tuple[np.ndarray, np.ndarray]:
        rep.restore(rep.vector.state(x))
        rep.set_inputs(inputs, u)
        if not step:
            return np.zeros(0), rep.outputs(outputs)
        rep.step()
        return rep.vector.values(rep.core()), np.zeros(0)

    def jacobian(f: Callable[[np.ndarray], np.ndarray], v0: np.ndarray) -> np.ndarray:
        columns = []
        for j in range(len(v0)):
            d = relative * max(abs(v0[j]), 1.0)
            up, down = v0.copy(), v0.copy()
            up[j] += d
            down[j] -= d
            columns.append((f(up) - f(down)) / (2.0 * d))
        return np.array(columns).T.reshape(-1, len(v0)) if columns else np.zeros((0, 0))

    try:
        n, m, p = len(x0), len(u0), len(outputs)
        A = jacobian(lambda x: run(x, u0, True)[0], x0).reshape(n, n)
        B = jacobian(lambda u: run(x0, u, True)[0], u0).reshape(n, m)
        C = jacobian(lambda x: run(x, u0, False)[1], x0).reshape(p, n)
        D = jacobian(lambda u: run(x0, u, False)[1], u0).reshape(p, m)
    finally:
        rep.restore(None)
    A, B, C, D = _minimal(A, B, C, D)
    if not np.all(np.isfinite(A)):
        raise LinearizationError(f"component '{ctx.component}': its step map is not finite at t = {ctx.time:g} s")
    return AnalyticModel(A, B, C, D, inputs=tuple(inputs), outputs=tuple(outputs), dt=ctx.step)


def _reached(edges: np.ndarray, start: np.ndarray) -> np.ndarray:
    """States reached from ``start`` along ``edges[i, j]`` (j -> i)."""
    reached = start.copy()
    frontier = start.copy()
    while frontier.any():
        frontier = edges[:, frontier].any(axis=1) & ~reached
        reached |= frontier
    return reached


def _minimal(A, B, C, D):
    """The states the inputs reach and the outputs see, by the structure of ``(A, B, C)``.

    A state entry that no input reaches through ``B`` and ``A`` (a constant,
    a cached parameter) or that reaches no output through ``A`` and ``C`` (a
    diagnostic) is dropped.  The test is on exact zeros: central differences
    give exact zeros where an entry does not enter the computation at all,
    and the scales of the entries (N, rad, m) differ too much for a
    numerical rank decision.
    """
    nonzero = A != 0.0
    reachable = _reached(nonzero, (B != 0.0).any(axis=1))
    seen = _reached(nonzero.T, (C != 0.0).any(axis=0))
    keep = reachable & seen
    return A[np.ix_(keep, keep)], B[keep], C[:, keep], D


def register_core_hook(model_name: str, slave_class: type, relative: float = RELATIVE) -> None:
    """Linearise every FMU of ``model_name`` through ``slave_class`` in process (:func:`step_map_model`)."""
    if not math.isfinite(relative) or relative <= 0.0:
        raise ValueError(f"relative perturbation must be positive, got {relative}")
    register_hook(model_name, lambda ctx: step_map_model(slave_class, ctx, relative))
