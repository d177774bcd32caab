"""Model-exchange FMUs as slaves: CVode integrates them over each communication step.

A :class:`ModelExchangeSlave` has the interface of a co-simulation
:class:`~cosim.fmi.slave.Slave`, so the master cannot tell the two apart.  Its
``do_step(t, h)`` integrates the FMU from ``t`` to ``t + h`` with the inputs
held (zero-order hold) using fmpy's CVode (BDF with a dense Newton solver, so
stiff models are fine; relative tolerance ``desc.tolerance``, absolute
tolerance that times the state nominals), the way ``fmpy.simulate_fmu`` drives
model exchange:

* **time events**: the integration stops at the ``nextEventTime`` the FMU
  announced;
* **state events**: CVode's root finder stops where an event indicator
  changes sign;
* **step events**: ``fmi*CompletedIntegratorStep`` is called after every
  integrator call when the FMU asks for it (``needsCompletedIntegratorStep``;
  CVode's internal steps are not exposed, as in fmpy);
* at each event the FMU enters event mode and its discrete states are
  updated (``fmi2NewDiscreteStates`` / ``fmi3UpdateDiscreteStates``) until
  they settle, then integration restarts from the new states;
* **input events**: discrete inputs and tunable parameters are only set in
  event mode, so a change of one at a communication point is an event there;
* ``terminateSimulation`` from an event update or a completed step ends the
  run as terminated.

The integrator restarts at every communication point: the held inputs jump
there, which invalidates the BDF history anyway, and a restart makes a step
depend on the FMU state alone.  Saving and restoring a slave (algebraic loops,
linearisation) therefore needs only ``getFMUstate``/``setFMUstate`` plus the
pending time event, and a replayed step gives the same bits.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model

from ..errors import FmuError, StepError
from .description import FmuDescription, Variable
from .slave import Slave, fmi3_logger, instantiate_fmi2, load_binary

__all__ = ["ModelExchangeSlave", "create_model_exchange_slave", "MAX_EVENT_ITERATIONS"]

MAX_EVENT_ITERATIONS = 100
"""Discrete-state updates allowed at one event before it counts as not settling."""

_MAX_INTEGRATOR_STEPS = 20_000  # internal CVode steps per call


class _HeldInputs:
    """Stands in for fmpy's input object: inputs are set before a step and held over it."""

    def apply(self, *args, **kwargs) -> None:
        pass


def _integrator_class():
    from fmpy.sundials import CVodeSolver

    class Integrator(CVodeSolver):
        """fmpy's CVode whose callbacks report an FMU failure instead of swallowing it."""

        failure: BaseException | None = None

        def f(self, t, y, ydot, user_data):
            try:
                return super().f(t, y, ydot, user_data)
            except Exception as exc:  # a ctypes callback cannot raise
                self.failure = exc
                return -1

        def g(self, t, y, gout, user_data):
            try:
                return super().g(t, y, gout, user_data)
            except Exception as exc:
                self.failure = exc
                return -1

    return Integrator


def _stop_time_function():
    try:
        from fmpy.sundials.libraries import sundials_cvode
        from fmpy.sundials.sundials_types import sunrealtype

        fn = sundials_cvode.CVodeSetStopTime
        fn.argtypes = [ctypes.c_void_p, sunrealtype]
        fn.restype = ctypes.c_int
        return fn
    except (ImportError, AttributeError):
        return None


@dataclass(frozen=True)
class _SavedState:
    """An FMU state and what the slave adds to it."""

    fmu_state: object
    next_event: float | None
    time: float


class ModelExchangeSlave(Slave):
    """A running model-exchange FMU, stepped like a co-simulation slave.

    Parameters
    ----------
    desc : FmuDescription
        The FMU, as used through model exchange (``desc.interface ==
        "model-exchange"``); ``desc.tolerance`` is the integrator's relative
        tolerance.
    name : str
        Instance name (the component name in the scenario).

    Attributes
    ----------
    events : dict of str to int
        Events handled so far, by kind: ``time``, ``state``, ``step``,
        ``input``.
    """

    def __init__(self, desc: FmuDescription, name: str):
        super().__init__(desc, name)
        me = desc.model_exchange
        if me is None:
            raise FmuError("the FMU offers no model exchange", str(desc.path), name)
        self._nx, self._nz = me.n_states, me.n_event_indicators
        self._needs_step_call = me.needs_completed_integrator_step
        self.tolerance = desc.tolerance
        self._solver = None
        self._set_stop_time = None
        self._next_event: float | None = None
        self._continuous = False
        self._terminate_pending = False
        self._discrete_in: list[int] = []
        self._last_discrete = np.zeros(0)
        self.events = {"time": 0, "state": 0, "step": 0, "input": 0}

    # -- version-specific calls ----------------------------------------------
    def _update_discrete(self) -> tuple:
        raise NotImplementedError

    def _get_derivatives(self):
        raise NotImplementedError

    # -- modes -----------------------------------------------------------------
    def _event_iteration(self) -> bool:
        """Update discrete states until they settle; ``True`` when the FMU asks to terminate."""
        fn = self._fn("NewDiscreteStates" if self.desc.major == 2 else "UpdateDiscreteStates")
        for _ in range(MAX_EVENT_ITERATIONS):
            needs_more, terminate, _, _, defined, next_time = self._guard(fn, self._update_discrete)
            if terminate:
                return True
            if not needs_more:
                self._next_event = float(next_time) if defined else None
                return False
        raise self._fail(fn, "error", message=f"discrete states did not settle in {MAX_EVENT_ITERATIONS} updates")

    def _enter_event_mode(self) -> None:
        self._guard(self._fn("EnterEventMode"), self._fmu.enterEventMode)
        self._continuous = False

    def _enter_continuous_time_mode(self) -> None:
        self._guard(self._fn("EnterContinuousTimeMode"), self._fmu.enterContinuousTimeMode)
        self._continuous = True

    def _handle_event(self) -> bool:
        """Event mode, discrete updates, back to continuous time; ``True`` to terminate."""
        self._enter_event_mode()
        terminate = self._event_iteration()
        self._enter_continuous_time_mode()
        return terminate

    def exit_initialization(self) -> None:
        """Leave initialization mode, do the initial event iteration, enter continuous time."""
        super().exit_initialization()
        self._terminate_pending = self._event_iteration()
        self._enter_continuous_time_mode()

    # -- values ------------------------------------------------------------------
    def bind(self, inputs, in_buffer, outputs, out_buffer) -> None:
        super().bind(inputs, in_buffer, outputs, out_buffer)
        self._discrete_in = [i for i, v in enumerate(inputs) if v.variability != "continuous"]
        self._last_discrete = np.full(len(self._discrete_in), np.nan)

    def set_inputs(self) -> None:
        """Pass the bound inputs to the FMU; a changed discrete input is an event."""
        if self._continuous and self._discrete_in:
            now = self._in_buffer[self._discrete_in]
            if not np.array_equal(now, self._last_discrete):
                self._enter_event_mode()
                super().set_inputs()
                self._last_discrete = now.copy()
                self.events["input"] += 1
                self._terminate_pending |= self._event_iteration()
                self._enter_continuous_time_mode()
                return
        super().set_inputs()
        if self._discrete_in:
            self._last_discrete = self._in_buffer[self._discrete_in].copy()

    def set_value(self, var: Variable, value) -> None:
        """Set a variable; parameters and discrete inputs go through event mode while running."""
        if self._continuous and (var.causality != "input" or var.variability != "continuous"):
            self._enter_event_mode()
            super().set_value(var, value)
            self.events["input"] += 1
            self._terminate_pending |= self._event_iteration()
            self._enter_continuous_time_mode()
            return
        super().set_value(var, value)

    # -- integration ---------------------------------------------------------------
    def _integrator(self, t: float):
        if self._solver is None:
            fmu = self._fmu
            self._solver = _integrator_class()(
                nx=self._nx, nz=self._nz,
                get_x=fmu.getContinuousStates, set_x=fmu.setContinuousStates,
                get_dx=self._get_derivatives(), get_z=fmu.getEventIndicators,
                get_nominals=fmu.getNominalsOfContinuousStates, set_time=fmu.setTime,
                input=_HeldInputs(), startTime=t, relativeTolerance=self.tolerance,
                maxNumSteps=_MAX_INTEGRATOR_STEPS,
            )
            self._set_stop_time = _stop_time_function()
        else:
            self._solver.reset(t)
        return self._solver

    def _integrate(self, solver, t: float, target: float) -> tuple[bool, float]:
        """Integrate from ``t`` towards ``target``; (state event found, time reached)."""
        if self._set_stop_time is not None:
            self._set_stop_time(solver.cvode_mem, target)
        solver.failure = None
        try:
            state_event, _, reached = solver.step(t, target)
        except RuntimeError as exc:
            failure = solver.failure
            if isinstance(failure, FMICallException):
                raise self._fail(failure.function or "integrator callback", failure.status) from None
            if isinstance(failure, StepError):
                raise failure from None
            why = f": {failure}" if failure is not None else f": {exc}"
            raise self._fail("CVode", "error", message=f"the integrator failed between t={t:.9g} s "
                                                        f"and t={target:.9g} s{why}") from None
        return bool(state_event), float(reached)

    def do_step(self, t: float, h: float, may_roll_back: bool = False) -> bool:
        """Integrate from ``t`` to ``t + h`` with the inputs held, handling every event on the way.

        Returns
        -------
        bool
            ``True`` when the FMU asks to terminate the simulation.
        """
        self.time = t
        if self._terminate_pending:
            return True
        t_end = t + h
        fuzz = 1e-12 * max(1.0, abs(t_end))  # times closer than this are one instant
        solver = self._integrator(t)
        time = t
        set_time = self._fmu.setTime
        while t_end - time > fuzz:
            target, time_event = t_end, False
            if self._next_event is not None and self._next_event <= t_end + fuzz:
                target, time_event = (self._next_event if self._next_event < t_end - fuzz else t_end), True
            state_event = False
            if target - time > fuzz:
                state_event, time = self._integrate(solver, time, target)
            else:
                time = max(time, target)
            self.time = time
            self._guard(self._fn("SetTime"), set_time, time)
            step_event = False
            if self._needs_step_call:
                step_event, terminate = self._guard(
                    self._fn("CompletedIntegratorStep"), self._fmu.completedIntegratorStep, not may_roll_back)
                if terminate:
                    return True
            time_event = time_event and time >= target - fuzz
            if state_event or step_event or time_event:
                self.events["state"] += state_event
                self.events["step"] += bool(step_event)
                self.events["time"] += time_event
                if self._handle_event():
                    return True
                solver.reset(time)
        self.time = t_end
        return False

    # -- the model equations (linearisation) --------------------------------------
    @property
    def n_states(self) -> int:
        """Number of continuous states."""
        return self._nx

    def state_variables(self) -> tuple[tuple[Variable, Variable], ...]:
        """``(state, derivative)`` variables in the order of the state vector (``<ModelStructure>``).

        Raises
        ------
        FmuError
            If the model structure does not list one derivative per state.
        """
        from fmpy import read_model_description

        md = read_model_description(str(self.desc.unzip_dir), validate=False)
        by_name = self.desc.by_name
        pairs = tuple((by_name[d.variable.derivative.name], by_name[d.variable.name]) for d in md.derivatives
                      if d.variable is not None and d.variable.derivative is not None)
        if len(pairs) != self._nx:
            raise FmuError(f"<ModelStructure> lists {len(pairs)} state derivatives for {self._nx} continuous states",
                           str(self.desc.path), self.name)
        return pairs

    def _vector(self, short: str, call, n: int) -> np.ndarray:
        out = np.zeros(n)
        if n:
            self._guard(self._fn(short), call, out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), n)
        return out

    def continuous_states(self) -> np.ndarray:
        """The continuous states ``x`` (``fmi*GetContinuousStates``)."""
        return self._vector("GetContinuousStates", self._fmu.getContinuousStates, self._nx)

    def set_continuous_states(self, x: np.ndarray) -> None:
        """Set the continuous states (continuous-time mode; the integrator restarts at the next step)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        if self._nx:
            self._guard(self._fn("SetContinuousStates"), self._fmu.setContinuousStates,
                        x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), self._nx)

    def state_derivatives(self) -> np.ndarray:
        """``x'`` at the current states, inputs and time (``fmi2GetDerivatives``, FMI 3.0's equivalent)."""
        short = "GetDerivatives" if self.desc.major == 2 else "GetContinuousStateDerivatives"
        return self._vector(short, self._get_derivatives(), self._nx)

    def state_nominals(self) -> np.ndarray:
        """Nominal values of the continuous states, as the FMU reports them (1 where it knows none)."""
        return self._vector("GetNominalsOfContinuousStates", self._fmu.getNominalsOfContinuousStates, self._nx)

    def event_indicators(self) -> np.ndarray:
        """The event indicators at the current states, inputs and time."""
        return self._vector("GetEventIndicators", self._fmu.getEventIndicators, self._nz)

    # -- state ---------------------------------------------------------------------
    def get_state(self) -> _SavedState:
        """Save the FMU state (``getFMUstate``) with the pending time event."""
        return _SavedState(super().get_state(), self._next_event, self.time)

    def set_state(self, state: _SavedState) -> None:
        """Restore a saved state; the integrator restarts from it at the next step."""
        super().set_state(state.fmu_state)
        self._next_event, self.time = state.next_event, state.time

    def free_state(self, state: _SavedState) -> None:
        """Free a saved state."""
        super().free_state(state.fmu_state)

    def free(self) -> None:
        """Free the integrator, then the instance."""
        self._solver = None
        super().free()


class _ModelExchange2(ModelExchangeSlave):
    def instantiate(self) -> None:
        instantiate_fmi2(self, FMU2Model)

    def enter_initialization(self, start: float, stop: float | None) -> None:
        self.time = start
        self._guard("fmi2SetupExperiment", self._fmu.setupExperiment, self.tolerance, start, stop)
        self._guard("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)

    def _bind_hot(self) -> None:
        f = self._fmu._functions
        self._comp = self._fmu.component
        self._set_real, self._get_real = f["fmi2SetReal"], f["fmi2GetReal"]
        self._set_extra = self._get_extra = ()

    def _update_discrete(self) -> tuple:
        return self._fmu.newDiscreteStates()

    def _get_derivatives(self):
        return self._fmu.getDerivatives


class _ModelExchange3(ModelExchangeSlave):
    def instantiate(self) -> None:
        load_binary(self, FMU3Model)
        self._guard("fmi3InstantiateModelExchange", self._fmu.instantiate, False, True, fmi3_logger(self))

    def enter_initialization(self, start: float, stop: float | None) -> None:
        self.time = start
        self._guard("fmi3EnterInitializationMode", self._fmu.enterInitializationMode, self.tolerance, start, stop)

    def _bind_hot(self) -> None:
        f = self._fmu._functions
        self._comp = self._fmu.component
        self._set_real, self._get_real = f["fmi3SetFloat64"], f["fmi3GetFloat64"]
        self._set_extra = (self._n_in,)
        self._get_extra = (self._n_out,)

    def _update_discrete(self) -> tuple:
        return self._fmu.updateDiscreteStates()

    def _get_derivatives(self):
        return self._fmu.getContinuousStateDerivatives


def create_model_exchange_slave(desc: FmuDescription, name: str) -> ModelExchangeSlave:
    """Create (not yet instantiate) a slave that integrates a model-exchange FMU.

    Parameters
    ----------
    desc : FmuDescription
        With ``desc.interface == "model-exchange"`` (see
        :meth:`~cosim.fmi.description.FmuDescription.using`).
    name : str
        Instance name.

    Raises
    ------
    FmuError
        If the FMU has no model-exchange interface.
    """
    if desc.model_exchange is None:
        raise FmuError("the FMU offers no model exchange", str(desc.path), name)
    if desc.interface != "model-exchange":
        desc = desc.using("model-exchange")
    return _ModelExchange2(desc, name) if desc.major == 2 else _ModelExchange3(desc, name)
