"""Continuous-time linear models of model-exchange FMUs from their state derivatives.

In continuous-time mode a model-exchange FMU is ``x' = f(x, u)``,
``y = g(x, u)`` in its continuous states ``x``, real inputs ``u`` and real
outputs ``y``.  At an operating point (after a communication point) the
Jacobians ``A = df/dx``, ``B = df/du``, ``C = dg/dx``, ``D = dg/du`` are the
exact continuous model of the component; the master's zero-order hold samples
it at the communication step.

They come from the FMU's directional derivatives when it provides them (with
respect to the states and state derivatives of ``<ModelStructure>``),
otherwise from central differences: each state and input in turn is moved by
``relative * max(|value|, nominal)`` up and down (state nominals as the FMU
reports them, input nominals as declared).  The differences are repeated with
perturbations ``check_factor`` times larger, and the relative disagreement of
the two is the model's consistency, as for an identified component.

Nothing is integrated and time does not move: states and inputs are set and
derivatives and outputs read.  The FMU state is saved before and restored
after (where the FMU can save it), and states and inputs are set back to their
values, so that the co-simulation continues as if nothing had happened.

An event indicator exactly at zero at the operating point is reported: the
model is then that of one side of the switching surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import control
import numpy as np

from ..fmi.description import Variable
from ..fmi.model_exchange import ModelExchangeSlave

__all__ = ["StateDerivativeModel", "state_derivative_model"]


@dataclass(frozen=True)
class StateDerivativeModel:
    """``x' = A x + B u``, ``y = C x + D u`` of a model-exchange FMU at an operating point.

    Attributes
    ----------
    A, B, C, D : ndarray
        Jacobians in SI units of the FMU's variables (``A`` and ``B`` per
        second).
    states, inputs, outputs : tuple of str
        Variable names of the states (columns of ``A`` and ``C``), the inputs
        and the outputs.
    x0 : ndarray
        The states at the operating point.
    method : str
        ``"directional"`` (the FMU's directional derivatives) or
        ``"differences"`` (central differences).
    consistency : float
        Relative disagreement of the differences at two perturbation sizes;
        ``nan`` for directional derivatives.
    warnings : tuple of str
        Anything doubtful about the model.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    x0: np.ndarray = field(repr=False)
    method: str
    consistency: float = math.nan
    warnings: tuple[str, ...] = ()

    def minimal(self, rel_tol: float = 1e-9) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
        """The part of the model that the inputs move and the outputs see.

        The states are kept as they are when the model is minimal already.

        Parameters
        ----------
        rel_tol : float
            Rank tolerance, relative to the largest entry of ``A``, ``B``, ``C``.

        Returns
        -------
        tuple
            ``((A, B, C, D), hidden)``: the minimal model and the eigenvalues
            (1/s) of the modes left out.
        """
        A, B, C, D = self.A, self.B, self.C, self.D
        n = A.shape[0]
        if n == 0:
            return (A, B, C, D), np.zeros(0, dtype=complex)
        if B.shape[1] == 0 or C.shape[0] == 0:  # nothing moves the states, or nothing sees them
            return (np.zeros((0, 0)), np.zeros((0, B.shape[1])), np.zeros((C.shape[0], 0)), D), \
                np.linalg.eigvals(A)
        scale = max(np.max(np.abs(A)), np.max(np.abs(B)), np.max(np.abs(C)))
        if scale == 0.0:
            return (np.zeros((0, 0)), np.zeros((0, B.shape[1])), np.zeros((C.shape[0], 0)), D), \
                np.linalg.eigvals(A)
        reduced = control.minreal(control.ss(A, B, C, D), tol=rel_tol * scale, verbose=False)
        if reduced.nstates == n:
            return (A, B, C, D), np.zeros(0, dtype=complex)
        hidden = list(np.linalg.eigvals(A))
        for pole in np.linalg.eigvals(reduced.A) if reduced.nstates else ():
            hidden.pop(int(np.argmin(np.abs(np.array(hidden) - pole))))
        mats = tuple(np.asarray(m, dtype=float) for m in (reduced.A, reduced.B, reduced.C, reduced.D))
        return mats, np.array(hidden, dtype=complex)


def _values(slave: ModelExchangeSlave, variables: Sequence[Variable]) -> np.ndarray:
    return np.array([float(slave.get_value(v)) for v in variables])


def _directional(slave: ModelExchangeSlave, derivatives: list[Variable], knowns: list[Variable],
                 outputs: Sequence[Variable]) -> np.ndarray:
    """Columns ``d(x', y)/d known`` from ``fmi*GetDirectionalDerivative``."""
    unknowns = [*derivatives, *outputs]
    J = np.zeros((len(unknowns), len(knowns)))
    if unknowns:
        for j, known in enumerate(knowns):
            J[:, j] = slave.directional_derivative(unknowns, [known], [1.0])
    return J


def _differences(slave: ModelExchangeSlave, z0: np.ndarray, step: np.ndarray, inputs: Sequence[Variable],
                 outputs: Sequence[Variable]) -> np.ndarray:
    """Central differences ``d(x', y)/d(x, u)``; ``z = (x, u)`` moved by ``step``."""
    n = slave.n_states

    def evaluate(z: np.ndarray) -> np.ndarray:
        slave.set_continuous_states(z[:n])
        for var, value in zip(inputs, z[n:]):
            slave.set_value(var, float(value))
        return np.concatenate([slave.state_derivatives(), _values(slave, outputs)])

    J = np.zeros((n + len(outputs), len(z0)))
    for j in range(len(z0)):
        up, down = z0.copy(), z0.copy()
        up[j] += step[j]
        down[j] -= step[j]
        J[:, j] = (evaluate(up) - evaluate(down)) / (up[j] - down[j])  # the steps as represented
    return J


def _disagreement(a: np.ndarray, b: np.ndarray, scale: np.ndarray) -> float:
    """Largest difference of two Jacobians, per row relative to its largest entry, columns scaled."""
    sa, sb = a * scale[None, :], b * scale[None, :]
    ref = np.maximum(np.max(np.abs(sa), axis=1, initial=0.0), np.max(np.abs(sb), axis=1, initial=0.0))
    rows = ref > 0.0
    if not np.any(rows):
        return 0.0
    return float(np.max(np.abs(sa - sb)[rows] / ref[rows, None]))


def _crossings(slave: ModelExchangeSlave) -> list[str]:
    z = slave.event_indicators()
    at_zero = [str(k) for k in np.flatnonzero(z == 0.0)]
    if not at_zero:
        return []
    return [f"event indicator{'s' if len(at_zero) > 1 else ''} {', '.join(at_zero[:6])} (0-based) "
            f"{'are' if len(at_zero) > 1 else 'is'} exactly at a crossing at the operating point: the model is "
            f"that of one side of the switching surface"]


def state_derivative_model(slave: ModelExchangeSlave, inputs: Sequence[Variable], outputs: Sequence[Variable],
                           relative: float = 1e-4, check_factor: float = 10.0) -> StateDerivativeModel:
    """The continuous linear model of a live model-exchange FMU at its current state.

    Parameters
    ----------
    slave : ModelExchangeSlave
        In continuous-time mode at the operating point (after a communication
        point); left as it was found.
    inputs, outputs : sequence of Variable
        Real scalar inputs (columns of ``B``, ``D``) and outputs (rows of
        ``C``, ``D``).
    relative : float
        Central-difference perturbation, relative to ``max(|value|, nominal)``.
    check_factor : float
        The differences are repeated with perturbations this many times larger.

    Returns
    -------
    StateDerivativeModel

    Raises
    ------
    FmuError
        If ``<ModelStructure>`` does not list one derivative per state.
    StepError
        If the FMU refuses a call.
    """
    desc = slave.desc
    pairs = slave.state_variables()
    x0 = slave.continuous_states()
    u0 = _values(slave, inputs)
    warnings = _crossings(slave)
    saved = slave.get_state() if desc.can_get_set_state else None
    try:
        if desc.provides_directional_derivative:
            J = _directional(slave, [d for _, d in pairs], [*(s for s, _ in pairs), *inputs], outputs)
            method, consistency = "directional", math.nan
        else:
            nominal_u = np.array([abs(v.nominal) if v.nominal else 1.0 for v in inputs])
            scale = np.concatenate([np.maximum(np.abs(x0), np.abs(slave.state_nominals())),
                                    np.maximum(np.abs(u0), nominal_u)])
            z0 = np.concatenate([x0, u0])
            J = _differences(slave, z0, relative * scale, inputs, outputs)
            check = _differences(slave, z0, relative * check_factor * scale, inputs, outputs)
            method, consistency = "differences", _disagreement(J, check, scale)
    finally:
        if saved is not None:
            slave.set_state(saved)
            slave.free_state(saved)
        slave.set_continuous_states(x0)
        for var, value in zip(inputs, u0):
            slave.set_value(var, float(value))
    n = len(x0)
    return StateDerivativeModel(
        A=J[:n, :n], B=J[:n, n:], C=J[n:, :n], D=J[n:, n:], states=tuple(s.name for s, _ in pairs),
        inputs=tuple(v.name for v in inputs), outputs=tuple(v.name for v in outputs), x0=x0,
        method=method, consistency=consistency, warnings=tuple(warnings))
