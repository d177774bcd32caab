"""The operating point: a system run to a time and held there, its FMUs alive.

Linearisation needs the FMUs in the state a run reaches at time ``T``.  An
:class:`OperatingPoint` sets the slaves up the way :class:`cosim.Execution`
does (parameters, initialization, propagation of connected values), then
drives :class:`cosim.algorithm.FixedStepAlgorithm` macro step by macro step,
applying the scenario's events, until ``T``.  Events scheduled at ``T``
itself are not applied: they are what happens *after* the operating point
(a small step at ``T`` is how a linear prediction is checked).

No stop time is given to the FMUs, since identifying a component steps it
beyond ``T``.

At ``T`` each slave still holds the inputs of its last step: a controller
sampled every 1 ms holds those of ``T - 1 ms``, and a component later in the
stepping order will read outputs that earlier components compute at ``T``.
The operating point is the trajectory, so each component is given the inputs
it reads at its first step from ``T`` on: one period of the schedule is run
from the saved states, the inputs recorded, the states restored and the
recorded inputs set.  (Perturbing a component around stale inputs takes its
step map off the trajectory; in the MSS that made up slow unstable modes.)
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..algorithm import FixedStepAlgorithm
from ..errors import ScenarioError
from ..execution import initialize
from ..fmi.slave import Slave
from ..scenario import Scenario, load_scenario
from ..system import System, build_system
from ..time import to_ns, to_seconds
from .errors import LinearizationError

__all__ = ["OperatingPoint", "system_of"]


def system_of(scenario: Scenario | System | str | Path) -> System:
    """A validated system from a scenario file, a parsed scenario or a system."""
    if isinstance(scenario, System):
        return scenario
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    return build_system(scenario)


class OperatingPoint:
    """A system run from its start time to ``at`` and held there.

    Parameters
    ----------
    system : System
        The validated system.
    at : float
        Time of the operating point, s; a point of the base grid, not before
        the start time.

    Attributes
    ----------
    time : float
        The operating-point time, s.
    step_index : int
        Number of macro steps run (``time = start + step_index * H``).
    slaves : dict of str to Slave
        The live slaves, one per component.
    algorithm : FixedStepAlgorithm
        The master that ran them; its output vector holds the values at ``time``.

    Raises
    ------
    ScenarioError
        If ``at`` is before the start time or off the base grid.

    Examples
    --------
    >>> with OperatingPoint(system, at=2.0) as op:   # doctest: +SKIP
    ...     y = op.slaves["lag"].get_value(system.components["lag"].variable("y"))
    """

    def __init__(self, system: System, at: float):
        exp = system.scenario.experiment
        at_ns = to_ns(at)
        if at_ns < exp.start_ns or (at_ns - exp.start_ns) % exp.step_ns:
            raise ScenarioError(f"--at {at:g} s is not a point of the base grid (start {exp.start:g} s, "
                                f"step {exp.step:g} s)", system.scenario.file)
        self.system = system
        self.time = to_seconds(at_ns)
        self.step_index = (at_ns - exp.start_ns) // exp.step_ns
        self.slaves: dict[str, Slave] = {}
        self.algorithm: FixedStepAlgorithm | None = None
        try:
            self._setup()
            self._run()
            self._settle_inputs()
        except BaseException:
            self.close()
            raise

    def _setup(self) -> None:
        # No stop time: identification steps the FMUs past the operating point.
        self.algorithm, _ = initialize(self.system, self.slaves, None)

    def _run(self) -> None:
        exp = self.system.scenario.experiment
        events = sorted(self.system.events, key=lambda e: e.time_ns)
        at_ns = exp.start_ns + self.step_index * exp.step_ns
        ev_i = 0
        for k in range(self.step_index):
            t_ns = exp.start_ns + k * exp.step_ns
            while ev_i < len(events) and events[ev_i].time_ns <= t_ns and events[ev_i].time_ns < at_ns:
                ev = events[ev_i]
                self.slaves[ev.component].set_value(ev.variable, ev.value)
                ev_i += 1
            if self.algorithm.step(k):
                raise LinearizationError(f"a component asked to end the simulation at t={to_seconds(t_ns):g} s, "
                                         f"before the operating point {self.time:g} s")

    def _settle_inputs(self) -> None:
        """Give every component the inputs it reads at its first step from ``time`` on."""
        alg = self.algorithm
        if not all(slave.desc.can_get_set_state for slave in self.slaves.values()):
            return  # no replay possible; the inputs stay those of each component's last step
        saved = {name: (slave.get_state(), slave.time) for name, slave in self.slaves.items()}
        Y, Yprev = alg.Y.copy(), alg.Yprev.copy()
        period = math.lcm(*(c.decimation for c in self.system.components.values()))
        inputs: dict[str, np.ndarray] = {}
        try:
            for j in range(period):
                k = self.step_index + j
                alg.step(k)
                for name, plan in alg.plans.items():
                    if name not in inputs and k % plan.decimation == 0:
                        inputs[name] = plan.u.copy()
        finally:
            for name, slave in self.slaves.items():
                state, t = saved[name]
                slave.set_state(state)
                slave.free_state(state)
                slave.time = t
            alg.Y[:], alg.Yprev[:] = Y, Yprev
        for name, u in inputs.items():
            plan = alg.plans[name]
            plan.u[:] = u
            plan.slave.set_inputs()

    def close(self) -> None:
        """Terminate and free every slave (also after an error)."""
        for slave in self.slaves.values():
            slave.terminate()
        for slave in self.slaves.values():
            slave.free()
        self.slaves = {}

    def __enter__(self) -> "OperatingPoint":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
