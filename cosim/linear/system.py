"""A wired scenario, linearised: its components, its schedule and its closed loop.

:func:`linearize` runs a scenario to an operating point, linearises every
component there (:mod:`cosim.linear.components`) and wires the pieces with
the scenario's own connections in two ways:

* **continuous time**: the components' continuous models stacked and closed
  through the connection gains with python-control (unit-conversion gains
  included; offsets drop out of a linearisation).  This is the physics
  without the co-simulation; it exists when every component has a
  continuous model.
* **as scheduled**: the discrete-time model of what the master does
  (:mod:`cosim.linear.discrete`): sampling and hold at each component's rate,
  Gauss-Seidel or Jacobi ordering, algebraic loops solved at each step.

Both have one input channel at every real input of every component (added to
what the connection delivers) and, as outputs, every real output that a
connection reads (or every real output), so a small-signal response can be
compared with a co-simulation directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import control
import numpy as np

from ..scenario import Scenario
from ..system import Connection, System
from .components import ComponentModel, Perturbation, linearize_component, signal_name
from .discrete import ScheduledModel, schedule
from .errors import UnknownConnectionError
from .errors import LinearizationError
from .hooks import installed_hook_modules, load_hook_modules
from .operating import OperatingPoint, system_of
from .stability import Verdict, continuous_verdict

__all__ = ["LinearizedSystem", "linearize", "continuous_closed_loop", "resolve_breaks"]


@dataclass(frozen=True)
class LinearizedSystem:
    """A scenario linearised at an operating point.

    Attributes
    ----------
    system : System
        The validated system.
    time : float
        Operating-point time, s.
    start_step : int
        Its macro-step index.
    components : mapping of str to ComponentModel
        Linear model of every component.
    scheduled : ScheduledModel
        The closed loop as the master runs it (discrete time).
    continuous : control.StateSpace or None
        The continuous-time closed loop (``None`` when a component has no
        continuous model; :attr:`continuous_note` says which).
    continuous_note : str
        Why there is no continuous model, or an empty string.
    marginal_rate : float
        Poles growing no faster than this (1/s) are called marginal.
    """

    system: System = field(repr=False)
    time: float
    start_step: int
    components: Mapping[str, ComponentModel] = field(repr=False)
    scheduled: ScheduledModel = field(repr=False)
    continuous: control.StateSpace | None = field(repr=False)
    continuous_note: str = ""
    marginal_rate: float = 0.0

    @property
    def poles(self) -> np.ndarray:
        """Poles ``z`` of the schedule over one period (``dt = scheduled.dt``)."""
        return self.scheduled.poles()

    @property
    def verdict(self) -> Verdict:
        """Stability as scheduled."""
        return self.scheduled.verdict(self.marginal_rate)

    @property
    def continuous_poles(self) -> np.ndarray | None:
        """Poles ``s`` (1/s) of the continuous closed loop."""
        return None if self.continuous is None else np.asarray(self.continuous.poles())

    @property
    def continuous_verdict(self) -> Verdict | None:
        """Stability in continuous time (without the co-simulation's sampling)."""
        p = self.continuous_poles
        return None if p is None else continuous_verdict(p, self.marginal_rate)

    @property
    def remaining(self) -> float:
        """Time from the operating point to the scenario's stop time, s."""
        return max(self.system.scenario.experiment.stop - self.time, 0.0)

    def growth_note(self) -> str:
        """How much the fastest mode of the schedule grows or decays over the rest of the run."""
        v = self.verdict
        if self.remaining <= 0 or v.max_real in (None, -math.inf):
            return ""
        at = f" at {v.frequency:.3g} Hz" if v.frequency > 0 else " (real)"
        return (f"slowest-decaying mode{at} {'grows' if v.max_real > 0 else 'decays'} "
                f"x{v.growth(self.remaining):.3g} over the {self.remaining:.3g} s left of the run")

    @property
    def warnings(self) -> list[str]:
        """Every component's warnings, prefixed with its name."""
        return [f"{m.name}: {w}" for m in self.components.values() for w in m.warnings]

    def with_breaks(self, breaks: Sequence[Connection]) -> tuple[ScheduledModel, control.StateSpace | None]:
        """Scheduled and continuous models with connections broken (see :mod:`cosim.linear.margins`)."""
        sched = schedule(self.system, self.components, self.start_step, breaks)
        cont = None
        if self.continuous is not None:
            cont = continuous_closed_loop(self.system, self.components, breaks)
        return sched, cont

    def as_dict(self) -> dict:
        """JSON-ready summary (poles, verdicts, component models)."""
        def cplx(values):
            return [[float(v.real), float(v.imag)] for v in values]

        s = self.scheduled
        d = {"scenario": self.system.scenario.file, "time": self.time, "base_step": s.base_step,
             "period_steps": s.period, "algorithm": self.system.scenario.experiment.algorithm,
             "scheduled": {"dt": s.dt, "poles_z": cplx(_sorted(self.poles)), "verdict": self.verdict.as_dict(),
                           "remaining_s": self.remaining,
                           "growth_over_remaining": self.verdict.growth(self.remaining)},
             "continuous": None, "continuous_note": self.continuous_note,
             "inputs": list(s.inputs), "outputs": list(s.outputs),
             "components": {n: m.as_dict() for n, m in self.components.items()},
             "warnings": self.warnings}
        if self.continuous is not None:
            d["continuous"] = {"poles_s": cplx(_sorted(self.continuous_poles, continuous=True)),
                               "verdict": self.continuous_verdict.as_dict()}
        return d


def _sorted(poles: np.ndarray, continuous: bool = False) -> np.ndarray:
    key = (lambda p: -p.real) if continuous else (lambda p: -abs(p))
    return np.array(sorted(np.asarray(poles), key=key))


def continuous_closed_loop(system: System, models: Mapping[str, ComponentModel],
                           breaks: Sequence[Connection] = ()) -> control.StateSpace:
    """The continuous-time closed loop of the components' continuous models.

    The models are stacked (:func:`control.append`) and closed through the
    connection matrix with :func:`control.feedback` (positive sign, ``u = r +
    K y``), which is exact and solves algebraic loops; :func:`control.interconnect`
    gives the same system where it applies, but linearises numerically and
    refuses loops of direct feedthrough.

    Parameters
    ----------
    system : System
        The validated system (its connections).
    models : mapping of str to ComponentModel
        Component models, each with a continuous model.
    breaks : sequence of Connection
        Connections left open: the destination input keeps its input channel
        only, and the value the connection would deliver is appended to the
        outputs as ``w0, w1, ...``.

    Returns
    -------
    control.StateSpace
        Inputs: a channel at every real input (added to what the connection
        delivers); outputs: every real output, then the break readings.

    Raises
    ------
    ValueError
        If a component has no continuous model, or an algebraic loop has no
        unique solution.
    """
    names = list(system.components)
    missing = [n for n in names if models[n].continuous is None]
    if missing:
        raise ValueError(f"no continuous model for {', '.join(missing)}")
    in_off, out_off = {}, {}
    ni = no = 0
    for n in names:
        in_off[n], out_off[n] = ni, no
        ni += len(models[n].inputs)
        no += len(models[n].outputs)
    broken = {(c.dst_comp, c.dst.name) for c in breaks}
    K = np.zeros((ni, no))
    for c in system.connections:
        mi, mo = models[c.dst_comp], models[c.src_comp]
        if c.dst.name not in mi.inputs or c.src.name not in mo.outputs or (c.dst_comp, c.dst.name) in broken:
            continue
        K[in_off[c.dst_comp] + mi.inputs.index(c.dst.name), out_off[c.src_comp] + mo.outputs.index(c.src.name)] += c.gain
    Kw = np.zeros((len(breaks), no))
    for b, c in enumerate(breaks):
        Kw[b, out_off[c.src_comp] + models[c.src_comp].outputs.index(c.src.name)] = c.gain
    open_loop = control.append(*[models[n].continuous for n in names])
    closed = control.feedback(open_loop, K, sign=1)
    inputs = [signal_name(n, u) for n in names for u in models[n].inputs]
    outputs = [signal_name(n, y) for n in names for y in models[n].outputs] + [f"w{b}" for b in range(len(breaks))]
    C = np.vstack([closed.C, Kw @ closed.C])
    D = np.vstack([closed.D, Kw @ closed.D])
    return control.ss(closed.A, closed.B, C, D, inputs=inputs, outputs=outputs)


def resolve_breaks(system: System, texts: Sequence[str]) -> list[Connection]:
    """The connections that loop breaks name.

    Parameters
    ----------
    system : System
        The validated system.
    texts : sequence of str
        ``"a.y -> b.u"`` (spaces do not matter); a connection written with
        slices in the scenario, ``"a.q[1:6] -> b.q[1:6]"``, names all its elements.

    Returns
    -------
    list of Connection

    Raises
    ------
    UnknownConnectionError
        Naming the first text that is no real-valued connection of the scenario.
    """
    def norm(s: str) -> str:
        return "".join(s.split())

    out: list[Connection] = []
    for text in texts:
        key = norm(text)
        hits = [c for c in system.connections if norm(c.label) == key]
        if not hits:
            hits = [c for c in system.connections if c.text and norm(c.text) == key]
        if not hits:
            import difflib

            close = difflib.get_close_matches(key, [norm(c.label) for c in system.connections], n=1)
            hint = f" (did you mean '{close[0].replace('->', ' -> ')}'?)" if close else ""
            raise UnknownConnectionError(f"--break '{text}' is not a connection of the scenario{hint}")
        for c in hits:
            if not (c.src.is_real and c.dst.is_real):
                raise UnknownConnectionError(f"--break '{text}': {c.label} carries a {c.src.type}, "
                                             f"not a real signal; only real connections can be broken")
            if c not in out:
                out.append(c)
    return out


def linearize(scenario: Scenario | System | str | Path, at: float, perturbation: Perturbation = Perturbation(),
              hook_modules: Sequence[str] = (), use_hooks: bool = True, all_outputs: bool = False,
              marginal_rate: float = 0.0
              ) -> LinearizedSystem:
    """Linearise a wired scenario at a time of its run.

    Parameters
    ----------
    scenario : Scenario, System, str or Path
        The scenario.
    at : float
        Operating-point time, s (a base-grid point); the scenario runs from its
        start to ``at`` first, with its events.
    perturbation : Perturbation
        Perturbation sizes and identification settings.
    hook_modules : sequence of str
        Modules to import first; they register analytic hooks.  The hook
        modules installed packages declare (:func:`~cosim.linear.hooks.installed_hook_modules`)
        are imported as well.
    use_hooks : bool
        Use registered analytic hooks (otherwise identify every component).
    all_outputs : bool
        Model every real output; by default only the outputs that connections
        read (and the system's inputs and outputs are those).
    marginal_rate : float
        Poles growing no faster than this (1/s) are called marginal in the
        verdicts, e.g. modes too slow to matter over the run, or below what
        an identified model resolves.

    Returns
    -------
    LinearizedSystem

    Raises
    ------
    ScenarioError, FmuError
        For a scenario that cannot be run.
    LinearizationError
        For a component that cannot be linearised.

    Examples
    --------
    >>> lin = linearize("scenarios/coupled-oscillators.yaml", at=1.0)   # doctest: +SKIP
    >>> print(lin.verdict)                                              # doctest: +SKIP
    stable (max |z| = 0.9998 at dt = 0.001 s, ...)
    """
    if not (marginal_rate >= 0.0 and math.isfinite(marginal_rate)):
        raise LinearizationError(f"the marginal rate must be a finite rate >= 0 (1/s), not {marginal_rate}")
    system = system_of(scenario)
    load_hook_modules(list(hook_modules) + (installed_hook_modules() if use_hooks else []))
    read = {(c.src_comp, c.src.name) for c in system.connections}
    period = math.lcm(*(c.decimation for c in system.components.values()))
    with OperatingPoint(system, at) as op:
        models = {name: linearize_component(comp, op.slaves[name], perturbation, use_hooks,
                                            None if all_outputs else [v for (n, v) in read if n == name],
                                            phases=period // comp.decimation)
                  for name, comp in system.components.items()}
        start = op.step_index
    sched = schedule(system, models, start)
    cont, note = None, ""
    missing = [n for n, m in models.items() if m.continuous is None]
    if missing:
        note = f"no continuous model for {', '.join(missing)} (not a sampled continuous system)"
    else:
        try:
            cont = continuous_closed_loop(system, models)
        except (ValueError, np.linalg.LinAlgError) as exc:
            note = f"the continuous closed loop cannot be formed: {exc}"
    return LinearizedSystem(system, op.time, start, models, sched, cont, note, marginal_rate)
