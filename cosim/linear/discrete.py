"""The co-simulation schedule as a linear periodic discrete-time system.

What the master does in one macro step (:class:`cosim.algorithm.FixedStepAlgorithm`)
is, once every component is replaced by its linear step map, a linear map of

* ``z``: the states of every component and the output vector the master
  holds (each component's outputs as read after its last step), and
* ``r``: one additive channel at every real input of every component (for an
  unconnected input, its value; for a connected one, a disturbance added to
  the connection),

reproduced here exactly: components step in the stepping order of
:func:`cosim.graph.stepping_order`, a component steps only at every
``decimation``-th macro step and then reads its inputs (Gauss-Seidel: the
values as they are at its turn; Jacobi: as they were at the start of the
macro step), its outputs are held in between, and the components of an
algebraic loop step together with their loop inputs solved for consistency.

With decimations ``d_i`` the macro-step maps repeat with the period
``N = lcm(d_i)``; composing one period (lifting) gives a time-invariant
system at ``dt = N H`` whose poles decide the stability of the schedule,
including instability that comes only from the step rates.

A connection can be *broken*: the destination then reads an independent
input ``v`` instead of the source, and the value it would have read, ``w``,
becomes an output, sampled at each step of the destination within the period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import control
import numpy as np

from ..graph import stepping_order
from ..system import Connection, System
from .components import ComponentModel, signal_name
from .stability import Verdict, discrete_verdict

__all__ = ["StepMatrices", "ScheduledModel", "schedule"]


@dataclass(frozen=True)
class StepMatrices:
    """One macro step: ``z+ = Phi z + G r + Gv v``; reads ``w = Wz z + Wr r + Wv v``.

    Attributes
    ----------
    Phi, G, Gv : ndarray
        State transition, input-channel and break-input matrices.
    reading : tuple of int
        Breaks whose destination steps (and reads) at this macro step; the rows
        of ``Wz, Wr, Wv`` in that order.
    Wz, Wr, Wv : ndarray
        What those destinations read through the broken connections.
    """

    Phi: np.ndarray
    G: np.ndarray
    Gv: np.ndarray
    reading: tuple[int, ...]
    Wz: np.ndarray
    Wr: np.ndarray
    Wv: np.ndarray


@dataclass(frozen=True)
class ScheduledModel:
    """The linear co-simulation schedule from an operating point.

    Attributes
    ----------
    base_step : float
        Macro step ``H``, s.
    period : int
        Macro steps per period ``N`` (least common multiple of the decimations).
    start_step : int
        Macro-step index of the operating point (fixes the phase of the schedule).
    inputs : tuple of str
        Input channels ``component.variable`` (every real input).
    outputs : tuple of str
        Outputs ``component.variable`` (every real output, as the master holds it).
    states : tuple of str
        Names of the entries of ``z``.
    breaks : tuple of str
        Broken connections, ``"a.y -> b.u"``.
    break_samples : tuple of (int, int)
        For each lifted break channel: the break and the macro step within the
        period at which its destination reads it.
    steps : tuple of StepMatrices
        The macro steps of one period, from ``start_step`` on.
    lifted : control.StateSpace
        One period as a time-invariant system at ``dt = N H``: inputs the
        channels ``r`` (held over the period) then the lifted break inputs;
        outputs the held outputs at the start of the period then the lifted
        break readings.
    """

    base_step: float
    period: int
    start_step: int
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    breaks: tuple[str, ...]
    break_samples: tuple[tuple[int, int], ...]
    steps: tuple[StepMatrices, ...] = field(repr=False)
    lifted: control.StateSpace = field(repr=False)

    @property
    def dt(self) -> float:
        """Period of the lifted system, s."""
        return self.period * self.base_step

    def poles(self) -> np.ndarray:
        """Eigenvalues ``z`` of the one-period map (at ``dt = N H``)."""
        A = self.lifted.A
        return np.linalg.eigvals(A) if A.size else np.zeros(0, dtype=complex)

    def verdict(self, marginal_rate: float = 0.0) -> Verdict:
        """Stability of the schedule (poles growing up to ``marginal_rate`` 1/s count as marginal)."""
        return discrete_verdict(self.poles(), self.dt, marginal_rate)

    def loop(self) -> control.StateSpace:
        """The break transfer ``P: v -> w`` over one period (lifted; ``r = 0``).

        The loop is closed by ``v = w``; in the negative-feedback convention of
        margins the loop transfer is ``L = -P``.
        """
        nr, ny = len(self.inputs), len(self.outputs)
        s = self.lifted
        return control.ss(s.A, s.B[:, nr:], s.C[ny:, :], s.D[ny:, nr:], s.dt)

    def simulate(self, r: np.ndarray, z0: np.ndarray | None = None) -> np.ndarray:
        """Response of the held outputs to input channels, macro step by macro step.

        Parameters
        ----------
        r : ndarray, shape (K, n_inputs)
            Input-channel deviations at macro steps ``start_step`` ..
            ``start_step + K - 1`` (a component sees them when it steps).
        z0 : ndarray, optional
            Initial deviation of ``z`` (default zero).

        Returns
        -------
        ndarray, shape (K + 1, n_outputs)
            Output deviations at ``start + k H`` for ``k = 0 .. K`` (relative to
            the operating point).  Broken connections, if any, stay open
            (``v = 0``).
        """
        r = np.atleast_2d(np.asarray(r, dtype=float))
        nz = len(self.states)
        ny = len(self.outputs)
        z = np.zeros(nz) if z0 is None else np.asarray(z0, dtype=float).copy()
        out = np.empty((len(r) + 1, ny))
        out[0] = z[nz - ny:]
        for k in range(len(r)):
            m = self.steps[k % self.period]
            z = m.Phi @ z + m.G @ r[k]
            out[k + 1] = z[nz - ny:]
        return out


def _lcm(values: Sequence[int]) -> int:
    out = 1
    for v in values:
        out = out * v // math.gcd(out, v)
    return out


class _Layout:
    """Where every state, held output and input channel sits."""

    def __init__(self, system: System, models: Mapping[str, ComponentModel]):
        self.names = [c for c in system.components]
        self.models = models
        self.x: dict[str, slice] = {}
        off = 0
        for c in self.names:
            self.x[c] = slice(off, off + models[c].order)
            off += models[c].order
        self.nx = off
        self.y: dict[str, slice] = {}
        for c in self.names:
            self.y[c] = slice(off, off + len(models[c].outputs))
            off += len(models[c].outputs)
        self.nz = off
        self.r: dict[str, slice] = {}
        off = 0
        for c in self.names:
            self.r[c] = slice(off, off + len(models[c].inputs))
            off += len(models[c].inputs)
        self.nr = off

    def y_row(self, comp: str, output: str) -> int | None:
        outs = self.models[comp].outputs
        return self.y[comp].start + outs.index(output) if output in outs else None


def _connection_map(system: System, models: Mapping[str, ComponentModel]) -> dict[tuple[str, str], Connection]:
    """Real connections by destination ``(component, input)``."""
    out = {}
    for c in system.connections:
        if c.dst.name in models[c.dst_comp].inputs and c.src.name in models[c.src_comp].outputs:
            out[(c.dst_comp, c.dst.name)] = c
    return out


def _solved_groups(system: System) -> list[tuple[tuple[str, ...], bool]]:
    """Stepping order; a group is solved as an algebraic loop as the algorithm decides."""
    looped = {c for loop in system.loops for c in loop.components}
    return [(g, len(g) > 1 or g[0] in looped) for g in stepping_order(system)]


def _phase(k: int, start: int, decimation: int) -> int:
    """How many steps a component of this decimation has taken from macro step ``start`` to ``k``."""
    return k // decimation - (-(-start // decimation))


def _macro_step(k: int, system: System, lay: _Layout, conns: dict, broken: dict[tuple[str, str], int],
                groups, jacobi: bool, nb: int, start: int) -> StepMatrices:
    nz, nr = lay.nz, lay.nr
    ncol = nz + nr + nb
    Z = np.zeros((nz, ncol))
    Z[:, :nz] = np.eye(nz)
    Z0 = Z.copy() if jacobi else None
    reading: list[int] = []
    w_rows: list[np.ndarray] = []
    for group, solved in groups:
        if k % system.components[group[0]].decimation:
            continue
        src = Z0 if jacobi else Z
        inner = set(group) if solved else set()
        models = [lay.models[c] for c in group]
        maps = [m.input_maps(_phase(k, start, system.components[c].decimation)) for c, m in zip(group, models)]
        n_in = [len(m.inputs) for m in models]
        n_out = [len(m.outputs) for m in models]
        in_off = np.concatenate([[0], np.cumsum(n_in)]).astype(int)
        out_off = np.concatenate([[0], np.cumsum(n_out)]).astype(int)
        U = np.zeros((in_off[-1], ncol))
        G_int = np.zeros((in_off[-1], out_off[-1]))
        reads = []  # (break, src comp, output, gain)
        for gi, (c, m) in enumerate(zip(group, models)):
            for j, name in enumerate(m.inputs):
                row = in_off[gi] + j
                U[row, nz + lay.r[c].start + j] = 1.0
                key = (c, name)
                conn = conns.get(key)
                if key in broken:
                    b = broken[key]
                    U[row, nz + nr + b] = 1.0
                    if conn is not None:
                        reads.append((b, conn.src_comp, conn.src.name, conn.gain))
                elif conn is not None:
                    if conn.src_comp in inner:
                        si = group.index(conn.src_comp)
                        G_int[row, out_off[si] + lay.models[conn.src_comp].outputs.index(conn.src.name)] += conn.gain
                    else:
                        U[row] += conn.gain * src[lay.y_row(conn.src_comp, conn.src.name)]
        X = [Z[lay.x[c]] for c in group]
        CX = np.vstack([m.Cw @ x for m, x in zip(models, X)]) if out_off[-1] else np.zeros((0, ncol))
        Dp = np.zeros((out_off[-1], in_off[-1]))
        for gi, (_, dw) in enumerate(maps):
            Dp[out_off[gi]:out_off[gi + 1], in_off[gi]:in_off[gi + 1]] = dw
        if solved and G_int.any():
            Y_new = np.linalg.solve(np.eye(out_off[-1]) - Dp @ G_int, CX + Dp @ U)
            U = U + G_int @ Y_new
        else:
            Y_new = CX + Dp @ U
        for b, a, yname, gain in reads:
            if a in inner:
                si = group.index(a)
                w = gain * Y_new[out_off[si] + lay.models[a].outputs.index(yname)]
            else:
                w = gain * src[lay.y_row(a, yname)]
            reading.append(b)
            w_rows.append(w)
        for gi, (c, m, x, (b, _)) in enumerate(zip(group, models, X, maps)):
            u = U[in_off[gi]:in_off[gi + 1]]
            x_new = m.A @ x + b @ u
            Z[lay.y[c]] = Y_new[out_off[gi]:out_off[gi + 1]]
            Z[lay.x[c]] = x_new
    W = np.array(w_rows).reshape(len(w_rows), ncol)
    return StepMatrices(Z[:, :nz], Z[:, nz:nz + nr], Z[:, nz + nr:], tuple(reading),
                        W[:, :nz], W[:, nz:nz + nr], W[:, nz + nr:])


def schedule(system: System, models: Mapping[str, ComponentModel], start_step: int = 0,
             breaks: Sequence[Connection] = ()) -> ScheduledModel:
    """The linear co-simulation schedule of a system around an operating point.

    Parameters
    ----------
    system : System
        The validated system (order, decimations, connections, algorithm).
    models : mapping of str to ComponentModel
        The linear step map of every component.
    start_step : int
        Macro-step index of the operating point.
    breaks : sequence of Connection
        Connections to break (see the module docstring).

    Returns
    -------
    ScheduledModel
    """
    lay = _Layout(system, models)
    conns = _connection_map(system, models)
    broken = {(c.dst_comp, c.dst.name): b for b, c in enumerate(breaks)}
    groups = _solved_groups(system)
    jacobi = system.scenario.experiment.algorithm == "jacobi"
    nb = len(breaks)
    period = _lcm([c.decimation for c in system.components.values()])
    steps = tuple(_macro_step(start_step + j, system, lay, conns, broken, groups, jacobi, nb, start_step)
                  for j in range(period))

    samples = [(b, j) for j, s in enumerate(steps) for b in s.reading]
    nz, nr, nV = lay.nz, lay.nr, len(samples)
    index = {bj: i for i, bj in enumerate(samples)}
    T = np.zeros((nz, nz + nr + nV))
    T[:, :nz] = np.eye(nz)
    W = np.zeros((nV, nz + nr + nV))
    for j, s in enumerate(steps):
        S = np.zeros((nb, nV))
        for b in s.reading:
            S[b, index[(b, j)]] = 1.0
        for row, b in enumerate(s.reading):
            i = index[(b, j)]
            W[i] = s.Wz[row] @ T
            W[i, nz:nz + nr] += s.Wr[row]
            W[i, nz + nr:] += s.Wv[row] @ S
        T = s.Phi @ T
        T[:, nz:nz + nr] += s.G
        T[:, nz + nr:] += s.Gv @ S
    ny = nz - lay.nx
    C = np.vstack([np.hstack([np.zeros((ny, lay.nx)), np.eye(ny)]), W[:, :nz]])
    D = np.vstack([np.zeros((ny, nr + nV)), W[:, nz:]])
    H = system.scenario.experiment.step_ns / 1e9
    names = lay.names
    inputs = tuple(f"{c}.{u}" for c in names for u in models[c].inputs)
    outputs = tuple(f"{c}.{y}" for c in names for y in models[c].outputs)
    states = tuple([f"{c}.x{i + 1}" for c in names for i in range(models[c].order)]
                   + [f"{o} (held)" for o in outputs])
    labels = [c.label for c in breaks]
    lifted_in = [signal_name(*i.split(".", 1)) for i in inputs] + [f"v{b}@{j}" for b, j in samples]
    lifted_out = [signal_name(*o.split(".", 1)) for o in outputs] + [f"w{b}@{j}" for b, j in samples]
    lifted = control.ss(T[:, :nz], T[:, nz:], C, D, period * H, inputs=lifted_in, outputs=lifted_out)
    return ScheduledModel(H, period, start_step, inputs, outputs, states, tuple(labels), tuple(samples),
                          steps, lifted)
