"""Linear models of single components at an operating point.

A component is seen the way the master sees it: at each of its steps it is
given inputs, held over the step, and its outputs are read after the step.
Its linear model is therefore a discrete-time *step map* at its own step
``h`` (see :mod:`cosim.linear.realization`), obtained in one of two ways:

* **identified** (any co-simulation FMU that can save and restore its state):
  from the saved state at the operating point, each real input in turn is
  pulsed over one step, up and down, and the outputs are recorded for
  ``horizon`` steps; the central differences are the Markov parameters, from
  which :func:`~cosim.linear.realization.era` builds a minimal realization.
  The state is restored after every experiment.  Perturbations are scaled by
  each input's value and its declared ``nominal``; the whole identification is
  repeated with perturbations ``check_factor`` times larger and the two are
  compared (:attr:`ComponentModel.consistency`).  Where the FMU provides
  directional derivatives they give the instantaneous feedthrough, which is
  checked against the step map.
Within one period of the schedule a component steps ``phases`` times, and
its answer to an input may depend on which of those steps it is (an actuator
that interpolates a demand ramp over the controller's sample, counting from
the start of that sample).  Each later step is therefore pulsed as well, from
the same saved state after the nominal inputs were held over the steps
before it; where its responses differ from those of the first step, its own
input matrices are fitted to the same ``A`` and ``C'``
(:attr:`ComponentModel.phase_inputs`), so that the schedule uses at every
step the map the component actually applies there.

* **analytic**: a hook registered for the FMU's model name
  (:mod:`cosim.linear.hooks`) returns the matrices; the identification still
  runs as a check when the FMU can save its state.

* **derivatives** (a model-exchange FMU, integrated by the master, without a
  hook): its continuous model is the Jacobian of its state derivatives and
  outputs (:mod:`cosim.linear.derivatives`), reduced to the part its inputs
  move and its outputs see; the step map is its zero-order-hold sampling at
  the component's step, and the identification through the integrator still
  runs as a check when the FMU can save its state.

From the step map come the usual sampled form and, when the FMU is a sampled
continuous system, a continuous-time model (inverse zero-order hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import control
import numpy as np
import scipy.linalg

from ..errors import StepError
from ..fmi.description import FmuDescription, Variable
from ..fmi.model_exchange import ModelExchangeSlave
from ..fmi.slave import Slave
from ..system import Component
from .derivatives import state_derivative_model
from .errors import LinearizationError
from .hooks import HookContext, hook_for
from .realization import era, identify, response_scales, sampled_from_step_map, step_map_from_sampled, zoh_to_continuous

__all__ = ["Perturbation", "ComponentModel", "linearize_component", "real_inputs", "real_outputs", "signal_name"]


@dataclass(frozen=True)
class Perturbation:
    """How components are perturbed and identified.

    Attributes
    ----------
    relative : float
        Perturbation of each input, relative to ``max(|u|, nominal)``.
    check_factor : float
        The identification is repeated with perturbations this many times
        larger; the two must agree.
    tolerance : float
        Largest relative disagreement between the two, or between an analytic
        model and the identified one, before a warning.
    horizon : int
        Steps recorded after each pulse (at least 8).
    rank_tol : float
        Relative Hankel singular value below which a state is dropped.
    min_relative : float
        Smallest relative perturbation tried when smaller perturbations
        disagree with ``relative`` (a threshold inside the component).
    per_input : bool
        Realize each input on its own where one realization for all loses
        precision (:func:`~cosim.linear.realization.identify`): for inputs
        whose effects differ by many orders of magnitude; more states.
    """

    relative: float = 1e-4
    check_factor: float = 10.0
    tolerance: float = 1e-3
    horizon: int = 128
    rank_tol: float = 1e-6
    per_input: bool = False
    min_relative: float = 1e-9

    def __post_init__(self) -> None:
        if not (self.relative > 0 and self.check_factor > 1 and self.tolerance > 0 and self.horizon >= 8):
            raise ValueError("perturbation: relative > 0, check_factor > 1, tolerance > 0 and horizon >= 8 are needed")


@dataclass(frozen=True)
class ComponentModel:
    """The linear model of one component at an operating point.

    Attributes
    ----------
    name, model_name : str
        Component name and FMU ``modelName``.
    step : float
        The component's communication step ``h``, s.
    inputs, outputs : tuple of str
        Real input and output variable names (columns and rows).
    u0, y0 : ndarray
        Input and output values at the operating point.
    A, B, Cw, Dw : ndarray
        Step map: ``x+ = A x + B u``; outputs read after the step
        ``w = Cw x + Dw u`` (``u`` held over the step).
    sampled : control.StateSpace or None
        ``x_{k+1} = A x_k + B u_k``, ``y_k = C x_k + D u_k`` at ``dt = step``
        (``None`` if ``A`` is singular).
    continuous : control.StateSpace or None
        Continuous-time model whose zero-order-hold sampling is ``sampled``
        (``None`` when there is none, e.g. a dead-beat or delaying step map).
    method : str
        ``"analytic"``, ``"identified"``, ``"static"`` (identified, no state)
        or ``"derivatives"`` (a model-exchange FMU's state derivatives).
    consistency : float
        Relative disagreement between the two perturbation sizes (or between
        the analytic model and the identification; for ``"derivatives"`` the
        larger of the two); ``nan`` if not checked.
    fit_error : float
        Relative misfit of the realization to the measured responses.
    warnings : tuple of str
        Anything doubtful about this model.
    phase_inputs : tuple of (ndarray, ndarray)
        ``(B, D')`` at the component's 2nd, 3rd... step of the schedule
        period when they differ from ``(B, Dw)`` (which hold at its first
        step); empty for a component that answers alike at every step.  Only
        the scheduled model uses them; ``sampled`` and ``continuous`` are
        those of the first step.
    """

    name: str
    model_name: str
    step: float
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    u0: np.ndarray
    y0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Cw: np.ndarray
    Dw: np.ndarray
    sampled: control.StateSpace | None = field(repr=False)
    continuous: control.StateSpace | None = field(repr=False)
    method: str = "identified"
    consistency: float = math.nan
    fit_error: float = 0.0
    warnings: tuple[str, ...] = ()
    phase_inputs: tuple[tuple[np.ndarray, np.ndarray], ...] = field(default=(), repr=False)

    @property
    def order(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def input_maps(self, phase: int) -> tuple[np.ndarray, np.ndarray]:
        """``(B, D')`` at the component's step ``phase`` (0-based) of the schedule period."""
        if phase == 0 or not self.phase_inputs:
            return self.B, self.Dw
        return self.phase_inputs[(phase - 1) % len(self.phase_inputs)]

    @property
    def step_map(self) -> control.StateSpace:
        """The step map as a discrete system at ``dt = step``."""
        return control.ss(self.A, self.B, self.Cw, self.Dw, self.step,
                          inputs=[signal_name(self.name, u) for u in self.inputs],
                          outputs=[signal_name(self.name, y) for y in self.outputs], name=self.name)

    def as_dict(self) -> dict:
        """JSON-ready description (matrices as nested lists)."""
        def mat(m):
            return np.asarray(m).tolist()

        d = {"name": self.name, "model_name": self.model_name, "step": self.step, "method": self.method,
             "inputs": list(self.inputs), "outputs": list(self.outputs), "order": self.order,
             "u0": mat(self.u0), "y0": mat(self.y0),
             "step_map": {"A": mat(self.A), "B": mat(self.B), "C": mat(self.Cw), "D": mat(self.Dw)},
             "consistency": None if math.isnan(self.consistency) else self.consistency,
             "fit_error": self.fit_error, "warnings": list(self.warnings)}
        if self.phase_inputs:
            d["phase_inputs"] = [{"B": mat(b), "D": mat(dw)} for b, dw in self.phase_inputs]
        if self.continuous is not None:
            c = self.continuous
            d["continuous"] = {"A": mat(c.A), "B": mat(c.B), "C": mat(c.C), "D": mat(c.D)}
        return d


_MODEL_CHECK_STEPS = 1
"""Steps of the identified response an analytic or derivative model is checked on: the first,
whose response a moving operating point has had the least time to change."""


def signal_name(component: str, variable: str) -> str:
    """A python-control signal name for ``component.variable`` (no dots allowed there)."""
    return f"{component}:{variable.replace('.', ':')}"


def real_inputs(desc: FmuDescription) -> list[Variable]:
    """The scalar real inputs of an FMU, in model-description order."""
    return [v for v in desc.inputs() if v.is_real and not v.shape]


def real_outputs(desc: FmuDescription) -> list[Variable]:
    """The scalar real outputs of an FMU, in model-description order."""
    return [v for v in desc.outputs() if v.is_real and not v.shape]


def _nominals(desc: FmuDescription) -> dict[str, float]:
    """Declared ``nominal`` values of the variables that have one."""
    return {v.name: v.nominal for v in desc.variables if v.nominal is not None}


class _Probe:
    """Experiments on one live slave from a saved state; the state is restored after each."""

    def __init__(self, slave: Slave, inputs: list[Variable], outputs: list[Variable], u0: np.ndarray,
                 t0: float, h: float):
        self.slave, self.inputs, self.outputs, self.u0 = slave, inputs, outputs, u0
        self.t0, self.h = t0, h
        self.state = slave.get_state()

    def _set(self, u: np.ndarray) -> None:
        for var, value in zip(self.inputs, u):
            self.slave.set_value(var, float(value))

    def _get(self) -> np.ndarray:
        return np.array([float(self.slave.get_value(v)) for v in self.outputs])

    def pulse(self, j: int, du: float, steps: int, delay: int = 0) -> np.ndarray:
        """Outputs after each of ``steps`` steps when input ``j`` is ``u0 + du`` over the first.

        With ``delay`` the nominal inputs are held over that many steps first
        (the pulse falls on a later step of the schedule period).
        """
        self.slave.set_state(self.state)
        for m in range(delay):
            self._set(self.u0)
            self.slave.do_step(self.t0 + m * self.h, self.h, may_roll_back=True)
        u = self.u0.copy()
        u[j] += du
        out = np.empty((steps, len(self.outputs)))
        for m in range(steps):
            self._set(u)
            self.slave.do_step(self.t0 + (delay + m) * self.h, self.h, may_roll_back=True)
            out[m] = self._get()
            u = self.u0
        return out

    def instant(self, j: int, du: float) -> np.ndarray:
        """Outputs right after setting input ``j`` to ``u0 + du``, without a step."""
        self.slave.set_state(self.state)
        u = self.u0.copy()
        u[j] += du
        self._set(u)
        return self._get()

    def close(self) -> None:
        self.slave.set_state(self.state)
        self._set(self.u0)
        self.slave.free_state(self.state)


def _markov(probe: _Probe, du: np.ndarray, steps: int, delay: int = 0) -> np.ndarray:
    """Central-difference responses, shape (steps, p, m), to pulses after ``delay`` nominal steps."""
    m = len(du)
    w = np.zeros((steps, len(probe.outputs), m))
    for j in range(m):
        w[:, :, j] = (probe.pulse(j, du[j], steps, delay) - probe.pulse(j, -du[j], steps, delay)) / (2.0 * du[j])
    return w


def _smallest_agreeing(probe: _Probe, measured: np.ndarray, du: np.ndarray, consistency: float,
                       scale: np.ndarray, perturbation: Perturbation) -> tuple[np.ndarray, np.ndarray, float, str]:
    """Responses at the largest perturbation that smaller ones confirm.

    A threshold inside the component (a joint taken to be at rest below some
    rate, a dead zone) answers perturbations above it and below it
    differently, and two sizes both above it agree: the larger check alone
    cannot see it.  The perturbation is therefore also made ``check_factor``
    times smaller, and again while the two last sizes disagree, down to
    ``min_relative``: a linearisation is the limit of small perturbations.

    Returns
    -------
    tuple
        ``(responses, du, consistency, note)``; ``note`` is empty when the
        first size was confirmed.
    """
    f, horizon = perturbation.check_factor, perturbation.horizon
    size = perturbation.relative
    smaller = _markov(probe, du / f, horizon)
    drift = _relative_difference(smaller, measured, scale)
    if drift <= max(perturbation.tolerance, 10.0 * consistency):
        return measured, du, consistency, ""
    first, prev, small_du = drift, smaller, du / f
    size /= f
    while size / f >= perturbation.min_relative:
        nxt = _markov(probe, small_du / f, horizon)
        drift = _relative_difference(nxt, prev, scale)
        if drift <= perturbation.tolerance:
            return prev, small_du, drift, (
                f"perturbations of {perturbation.relative:g} and {perturbation.relative / f:g} (relative) "
                f"disagree by {first:.2g} (a threshold or dead zone between them): identified at {size:g}")
        prev, small_du, size = nxt, small_du / f, size / f
    # no size is confirmed by a smaller one: noise, not a threshold; keep the first size
    return measured, du, max(consistency, first), ""


def _phase_inputs(A, Cw, measured: np.ndarray, size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(B, D')`` that reproduce ``measured`` with the given ``A`` and ``C'`` (least squares).

    Rows are weighted by each output's response scale, so that weak outputs
    count as much as strong ones.
    """
    so, si = response_scales(measured, size)
    Dw = measured[0].copy()
    n = A.shape[0]
    if n == 0:
        return np.zeros((0, measured.shape[2])), Dw
    rows, x = [], Cw.copy()
    for _ in range(1, len(measured)):
        rows.append(x / so[:, None])
        x = x @ A
    O = np.vstack(rows)
    W = np.vstack([measured[k] / so[:, None] for k in range(1, len(measured))])
    B = np.linalg.lstsq(O, W, rcond=None)[0]
    return B, Dw


def _relative_difference(a: np.ndarray, b: np.ndarray, input_scale: np.ndarray | None = None) -> float:
    """Largest difference of two response sets, relative to each output's largest response."""
    so, si = response_scales(a, input_scale)
    return float(np.max(np.abs(a - b) * si[None, None, :] / so[None, :, None], initial=0.0))


def _pairwise_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference of two response sets, relative to each input-output pair's largest response.

    Unlike :func:`_relative_difference`, an input whose responses are small
    next to another input's (a drive's answer to its demand rate, next to its
    answer to the joint angle) counts on its own scale.  Pairs whose response
    is below 1e-9 of their output's largest are rounding noise and left out.
    """
    pair = np.max(np.abs(a), axis=0)
    significant = pair > 1e-9 * np.max(pair, axis=1, initial=0.0)[:, None]
    if not significant.any():
        return 0.0
    diff = np.max(np.abs(a - b), axis=0)
    return float(np.max(diff[significant] / pair[significant]))


def _instant_feedthrough(probe: _Probe, slave: Slave, du: np.ndarray) -> np.ndarray:
    """``dy/du`` right after setting the inputs: directional derivatives when provided."""
    desc = slave.desc
    if desc.provides_directional_derivative:
        probe.slave.set_state(probe.state)
        probe._set(probe.u0)
        cols = [slave.directional_derivative(probe.outputs, [var], [1.0]) for var in probe.inputs]
        return np.array(cols, dtype=float).T.reshape(len(probe.outputs), len(probe.inputs))
    D = np.zeros((len(probe.outputs), len(du)))
    for j in range(len(du)):
        D[:, j] = (probe.instant(j, du[j]) - probe.instant(j, -du[j])) / (2.0 * du[j])
    return D


def _feedthrough_warnings(desc: FmuDescription, inputs: list[str], outputs: list[str], instant: np.ndarray,
                          D: np.ndarray | None, tolerance: float) -> list[str]:
    """Contradictions between the declared direct feedthrough and what the FMU does.

    ``instant`` is ``dy/du`` read right after setting the inputs (or the
    directional derivatives), ``D`` the sampled model's feedthrough.
    """
    scale = max(np.max(np.abs(instant), initial=0.0), 0.0 if D is None else np.max(np.abs(D), initial=0.0))
    if scale == 0.0:
        return []
    thr = 10.0 * tolerance * scale
    out = []
    for i, name in enumerate(outputs):
        declared = set(desc.feedthrough(name))
        hidden = [u for j, u in enumerate(inputs) if u not in declared and abs(instant[i, j]) > thr]
        if hidden:
            out.append(f"'{name}' changes as soon as {', '.join(hidden[:4])} is set but does not declare it in "
                       f"ModelStructure: the master cannot see an algebraic loop through it")
        if D is not None:
            stale = [u for j, u in enumerate(inputs)
                     if u in declared and abs(instant[i, j]) <= thr and abs(D[i, j]) > thr]
            if stale:
                out.append(f"'{name}' declares a dependency on {', '.join(stale[:4])} but does not change when "
                           f"it is set, only after a step")
    return out


def _discretise(Ac, Bc, h):
    """Zero-order-hold sampling of ``(Ac, Bc)`` at ``h``."""
    n, m = Bc.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = Ac, Bc
    e = scipy.linalg.expm(big * h)
    return e[:n, :n], e[:n, n:]


def _response(A, B, Cw, Dw, steps: int) -> np.ndarray:
    out = np.empty((steps, Dw.shape[0], Dw.shape[1]))
    out[0] = Dw
    x = B.copy()
    for j in range(1, steps):
        out[j] = Cw @ x
        x = A @ x
    return out


def _from_model(A, B, C, D, dt: float, component: Component, h: float, measured, size,
                perturbation: Perturbation, source: str):
    """Step map, sampled and continuous matrices of a linear model at ``dt``, checked against ``measured``.

    ``dt`` is 0 (continuous: sampled by zero-order hold at ``h``) or ``h``;
    ``source`` names the model in messages.
    """
    if dt == 0:
        Ad, Bd = _discretise(A, B, h)
        continuous = (A, B, C, D)
    elif math.isclose(dt, h, rel_tol=1e-9):
        Ad, Bd = A, B
        cont = zoh_to_continuous(Ad, Bd, h)
        continuous = None if cont is None else (*cont, C, D)
    else:
        raise LinearizationError(f"component '{component.name}': {source} is sampled at "
                                 f"{dt:g} s, not at the component's step {h:g} s")
    Cw, Dw = step_map_from_sampled(Ad, Bd, C, D)
    consistency, warnings = math.nan, []
    if measured is not None:
        consistency, drift = _model_check((Ad, Bd, Cw, Dw), measured, size)
        warnings = _model_check_warnings(source, consistency, drift, len(measured), perturbation)
    return (Ad, Bd, Cw, Dw), (Ad, Bd, C, D), continuous, consistency, 0.0, warnings


def _model_check(step_map, measured: np.ndarray, size: np.ndarray) -> tuple[float, float]:
    """Largest relative error of a model's pulse responses against ``measured``: at the first steps, overall.

    The model holds at the instant; over the horizon a moving operating point
    drifts away from it, which is no error of the model: it is checked on
    the first steps only, the drift reported apart.
    """
    so, si = response_scales(measured, size)
    error = np.abs(measured - _response(*step_map, len(measured))) * si[None, None, :] / so[None, :, None]
    first = min(len(measured), _MODEL_CHECK_STEPS)
    return float(np.max(error[:first], initial=0.0)), float(np.max(error, initial=0.0))


def _model_check_warnings(source: str, consistency: float, drift: float, steps: int,
                          perturbation: Perturbation) -> list[str]:
    if consistency > perturbation.tolerance:
        return [f"{source} differs from the identified response to a pulse by {consistency:.2g} (relative) "
                f"at the first step"]
    if drift > perturbation.tolerance:
        return [f"{source} agrees with the identified response to a pulse at the first step ({consistency:.2g}) "
                f"and departs from it by {drift:.2g} within {steps} steps: the operating point moves, and a "
                f"model frozen at it drifts"]
    return []


def _check_with_smaller_pulses(probe_for, step_map, du: np.ndarray, size: np.ndarray,
                               perturbation: Perturbation, source: str):
    """Check a model against pulses ``check_factor`` times smaller, and again, down to ``min_relative``.

    A threshold inside the component (a joint taken to be at rest below some
    rate) answers pulses above it and below it differently; an analytic model
    is the limit of small perturbations, so the check pulses of the default
    size may sit on the other side. Returns ``(consistency, warnings)`` of
    the first size the model agrees with, or None if none does.
    """
    f = perturbation.check_factor
    relative, small = perturbation.relative, du
    probe = probe_for()
    try:
        while relative / f >= perturbation.min_relative:
            relative, small = relative / f, small / f
            measured = _markov(probe, small, perturbation.horizon)
            consistency, drift = _model_check(step_map, measured, size)
            if consistency <= perturbation.tolerance:
                note = (f"pulses of {perturbation.relative:g} (relative) reach past the component's linear range "
                        f"(a threshold, a dead zone, a strong nonlinearity); {source} agrees with pulses of "
                        f"{relative:g} ({consistency:.2g})")
                return consistency, [note] + _model_check_warnings(source, consistency, drift,
                                                                   len(measured), perturbation)
    finally:
        probe.close()
    return None


def _from_hook(hook, component: Component, ctx: HookContext, measured, size, perturbation: Perturbation):
    """Step map, sampled and continuous matrices from an analytic hook, checked against ``measured``."""
    model = hook(ctx)
    A, B, C, D = model.matrices(list(ctx.inputs), list(ctx.outputs))
    return _from_model(A, B, C, D, model.dt, component, ctx.step, measured, size, perturbation,
                       "the analytic model")


def _from_derivatives(slave: ModelExchangeSlave, component: Component, inputs: list[Variable],
                      outputs: list[Variable], h: float, measured, size, perturbation: Perturbation):
    """Step map, sampled and continuous matrices from a model-exchange FMU's state derivatives.

    The continuous model is reduced to its minimal part (a state the inputs
    do not move or the outputs do not see would be a spurious pole of the
    loop), then checked against ``measured`` like an analytic model.
    """
    model = state_derivative_model(slave, inputs, outputs, perturbation.relative, perturbation.check_factor)
    noise = 0.0 if math.isnan(model.consistency) else model.consistency
    (A, B, C, D), hidden = model.minimal(max(1e-9, 10.0 * noise))
    warnings = list(model.warnings)
    if model.consistency > perturbation.tolerance:
        warnings.append(f"central differences of the state derivatives at {perturbation.relative:g} and "
                        f"{perturbation.relative * perturbation.check_factor:g} (relative) disagree by "
                        f"{model.consistency:.2g}: the model is strongly nonlinear here")
    size_of = max(1.0, float(np.max(np.abs(np.linalg.eigvals(model.A)), initial=0.0)))
    unstable = hidden[hidden.real > 1e-9 * size_of]
    if unstable.size:
        warnings.append(f"unstable modes the inputs do not move or the outputs do not see are left out of the "
                        f"loop: {', '.join(f'{p:.4g}' for p in unstable[:4])} 1/s")
    step_map, sampled, continuous, check, fit, more = _from_model(
        A, B, C, D, 0.0, component, h, measured, size, perturbation,
        "the continuous model from the state derivatives")
    consistency = check if math.isnan(model.consistency) else max(model.consistency, float(np.nan_to_num(check)))
    return step_map, sampled, continuous, consistency, fit, warnings + more


def _from_identification(measured, size, consistency: float, h: float, perturbation: Perturbation):
    """Step map, sampled and continuous matrices from measured responses (ERA)."""
    warnings = []
    if consistency > perturbation.tolerance:
        warnings.append(f"perturbations of {perturbation.relative:g} and "
                        f"{perturbation.relative * perturbation.check_factor:g} (relative) disagree by "
                        f"{consistency:.2g}: the component is strongly nonlinear or noisy here")
    noise = consistency if not math.isnan(consistency) else 0.0
    mode_tol = min(perturbation.tolerance, max(10.0 * noise, 1e-9))
    if perturbation.per_input:
        real = identify(measured, perturbation.rank_tol, noise, mode_tol=mode_tol, input_scale=size,
                        precision=max(1e-6, 10.0 * noise))
    else:
        real = era(measured, perturbation.rank_tol, noise, mode_tol=mode_tol, input_scale=size)
    Ad, Bd, Cw, Dw = real.A, real.B, real.C, real.D
    if real.fit_error > perturbation.tolerance:
        warnings.append(f"the identified model of order {real.order} reproduces the responses only to "
                        f"{real.fit_error:.2g} (relative); a longer horizon may help")
    pre = sampled_from_step_map(Ad, Bd, Cw, Dw)
    sampled = continuous = None
    if pre is not None:
        # D = D' - C B cancels to rounding noise where there is no feedthrough
        C, D = pre
        level = np.maximum(np.abs(Dw), np.abs(C @ Bd))
        D = np.where(np.abs(D) <= max(1e-9, 10.0 * (noise + real.fit_error)) * level, 0.0, D)
        sampled = (Ad, Bd, C, D)
        cont = zoh_to_continuous(Ad, Bd, h)
        if cont is not None:
            continuous = (*cont, C, D)
    if continuous is None:
        warnings.append("the step map is not the sampling of a continuous system; "
                        "only the scheduled (discrete) model is available")
    return (Ad, Bd, Cw, Dw), sampled, continuous, consistency, real.fit_error, warnings


def linearize_component(component: Component, slave: Slave, perturbation: Perturbation = Perturbation(),
                        use_hooks: bool = True, outputs: Sequence[str] | None = None,
                        phases: int = 1) -> ComponentModel:
    """Linear model of a live component at its current state.

    Parameters
    ----------
    component : Component
        The component (its FMU description and step).
    slave : Slave
        Its live slave, at the operating point; left in the same state.
    perturbation : Perturbation
        Perturbation sizes, identification horizon and tolerances.
    use_hooks : bool
        Use an analytic hook registered for the FMU's model name.
    outputs : sequence of str, optional
        The real outputs to model (default: all).  Leaving out outputs no
        connection reads keeps the identified model minimal for the loop.
    phases : int
        Steps of the component in one period of the schedule; each later
        step is identified too (its input matrices, :attr:`ComponentModel.phase_inputs`).

    Returns
    -------
    ComponentModel

    Raises
    ------
    LinearizationError
        If the FMU can neither save its state nor be linearised by a hook or
        its state derivatives.
    """
    desc = component.desc
    inputs = real_inputs(desc)
    outputs = [v for v in real_outputs(desc) if outputs is None or v.name in outputs]
    in_names, out_names = [v.name for v in inputs], [v.name for v in outputs]
    h = component.step_ns / 1e9
    t0 = slave.time
    u0 = np.array([float(slave.get_value(v)) for v in inputs])
    y0 = np.array([float(slave.get_value(v)) for v in outputs])
    hook = hook_for(desc.model_name) if use_hooks else None
    from_derivatives = hook is None and isinstance(slave, ModelExchangeSlave)
    nominal = _nominals(desc)
    scale = np.array([max(abs(u), abs(nominal.get(v.name, 1.0))) for u, v in zip(u0, inputs)])

    # the state at the operating point, before any experiment, for a hook that rebuilds the model from it
    serialized = slave.serialize_state() if hook is not None and desc.can_serialize_state else None
    measured = feedthrough = None
    later: list[np.ndarray] = []  # responses to pulses at the later steps of the period
    size_notes: list[str] = []
    consistency = math.nan
    if desc.can_get_set_state:
        du = perturbation.relative * scale
        probe = _Probe(slave, inputs, outputs, u0, t0, h)
        try:
            try:
                measured = _markov(probe, du, perturbation.horizon)
            except StepError as exc:
                if hook is None and not from_derivatives:
                    raise
                # the model does not need the pulses, only its check does: a component that cannot
                # hold its inputs over the horizon here (a diverging run) is modelled unchecked
                size_notes.append(f"the pulses of the check failed ({exc}); the model is unchecked")
            if hook is None and not from_derivatives:
                check = _markov(probe, du * perturbation.check_factor, perturbation.horizon)
                consistency = _relative_difference(measured, check, scale)
                measured, du, consistency, note = _smallest_agreeing(probe, measured, du, consistency, scale,
                                                                     perturbation)
                if note:
                    size_notes.append(note)
                later = [_markov(probe, du, perturbation.horizon, delay) for delay in range(1, phases)]
            if inputs and outputs and measured is not None:
                feedthrough = _instant_feedthrough(probe, slave, du)
        finally:
            probe.close()
    elif hook is None and not from_derivatives:
        raise LinearizationError(f"component '{component.name}': its FMU cannot save and restore its state "
                                 f"(canGetAndSetFMUstate=false), so it cannot be identified; register an "
                                 f"analytic hook for model '{desc.model_name}'")

    if hook is not None:
        ctx = HookContext(component.name, desc.model_name, t0, h, dict(zip(in_names, u0)),
                          dict(zip(out_names, y0)), {v.name: val for v, val in component.parameters},
                          lambda name: slave.get_value(desc.by_name[name]),
                          serialized)
        step_map, sampled, continuous, consistency, fit, warnings = _from_hook(
            hook, component, ctx, measured, scale, perturbation)
        method = "analytic"
    elif from_derivatives:
        step_map, sampled, continuous, consistency, fit, warnings = _from_derivatives(
            slave, component, inputs, outputs, h, measured, scale, perturbation)
        method = "derivatives"
    else:
        step_map, sampled, continuous, consistency, fit, warnings = _from_identification(
            measured, scale, consistency, h, perturbation)
        method = "identified" if step_map[0].shape[0] else "static"
    if method in ("analytic", "derivatives") and measured is not None and consistency > perturbation.tolerance:
        # a threshold the check pulses cross and the model's small perturbations do not
        source = "the analytic model" if hook is not None else "the continuous model from the state derivatives"
        retried = _check_with_smaller_pulses(lambda: _Probe(slave, inputs, outputs, u0, t0, h), step_map,
                                             perturbation.relative * scale, scale, perturbation, source)
        if retried is not None:
            consistency, notes = retried
            warnings = [w for w in warnings if not w.startswith(f"{source} differs")] + notes
    Ad, Bd, Cw, Dw = step_map
    warnings = size_notes + warnings
    phase_inputs = ()
    noise = 0.0 if math.isnan(consistency) else consistency
    if any(_pairwise_difference(measured, w) > max(perturbation.tolerance, 10.0 * noise) for w in later):
        phase_inputs = tuple(_phase_inputs(Ad, Cw, w, scale) for w in later)
        misfit = max(_relative_difference(w, _response(Ad, b, Cw, dw, len(w)), scale)
                     for w, (b, dw) in zip(later, phase_inputs))
        fit = max(fit, misfit)
        if misfit > perturbation.tolerance:
            warnings.append(f"its answer depends on the step of the schedule period beyond its input matrices: "
                            f"the later steps are reproduced only to {misfit:.2g} (relative)")

    if feedthrough is not None:
        warnings += _feedthrough_warnings(desc, in_names, out_names, feedthrough,
                                          None if sampled is None else sampled[3], perturbation.tolerance)

    def ss(mats, dt):
        return control.ss(*mats, dt, inputs=[signal_name(component.name, u) for u in in_names],
                          outputs=[signal_name(component.name, y) for y in out_names], name=component.name)

    return ComponentModel(
        name=component.name, model_name=desc.model_name, step=h, inputs=tuple(in_names),
        outputs=tuple(out_names), u0=u0, y0=y0, A=Ad, B=Bd, Cw=Cw, Dw=Dw,
        sampled=None if sampled is None else ss(sampled, h),
        continuous=None if continuous is None else ss(continuous, 0),
        method=method, consistency=consistency, fit_error=fit, warnings=tuple(warnings),
        phase_inputs=phase_inputs)
