"""Co-simulation slaves: one running instance of an FMI 2.0 or 3.0 CS FMU.

This module and :mod:`cosim.fmi.model_exchange` (a slave that integrates a
model-exchange FMU) are the only ones that call FMU functions.  Set-up calls go through
fmpy's wrappers; the per-step calls (set inputs, ``doStep``, get outputs) call
the bound ctypes functions directly with preallocated arrays, because fmpy's
wrappers cost about a microsecond each.  Every bad status becomes a
:class:`~cosim.errors.StepError` naming the component, the FMI function, the
variable when there is one, the time, and the FMU's last log message.

Values of every FMI 3.0 type go through :meth:`Slave.set_value` and
:meth:`Slave.get_value` (Float64 scalars also through the hot path); a value
is converted to the variable's type and refused, not wrapped or truncated,
when it does not fit (an integer out of range, a fraction for an integer).
An element of an array variable is written by reading the whole array,
changing the element and writing the array back.

FMI 3.0 co-simulation FMUs are instantiated with ``eventModeUsed = false``
and ``earlyReturnAllowed = false``: the FMU handles its events inside
``fmi3DoStep``.  ``eventHandlingNeeded = true`` then only reports that it did
so (the FMI Reference FMUs do); it is counted in
:attr:`Slave.internal_events` and logged.  An early return is refused as a
failure, and ``terminateSimulation`` ends the run as terminated.
"""

from __future__ import annotations

import ctypes
from collections import deque
from typing import Iterable, Sequence

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy import calloc, free

from ..errors import FmuError, StepError
from .description import INTEGER_RANGES, FmuDescription, Variable

__all__ = ["Slave", "create_slave", "STATUS_NAMES"]

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")
_OK, _WARNING, _DISCARD = 0, 1, 2

_FMI3_SETTERS = {
    "Float64": "setFloat64", "Float32": "setFloat32", "Int8": "setInt8", "UInt8": "setUInt8",
    "Int16": "setInt16", "UInt16": "setUInt16", "Int32": "setInt32", "UInt32": "setUInt32",
    "Int64": "setInt64", "UInt64": "setUInt64", "Boolean": "setBoolean", "String": "setString",
    "Enumeration": "setInt64",
}
_FMI3_GETTERS = {k: "g" + v[1:] for k, v in _FMI3_SETTERS.items()}
_FMI2_SETTERS = {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger",
                 "Boolean": "setBoolean", "String": "setString"}
_FMI2_GETTERS = {k: "g" + v[1:] for k, v in _FMI2_SETTERS.items()}


def _status_name(status: int) -> str:
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"illegal status {status}"


class Slave:
    """A running instance of a co-simulation FMU.

    Parameters
    ----------
    desc : FmuDescription
        The FMU.
    name : str
        Instance name (the component name in the scenario).
    """

    def __init__(self, desc: FmuDescription, name: str):
        self.desc = desc
        self.name = name
        self.log: deque[str] = deque(maxlen=50)
        self.time = 0.0
        self._fmu = None
        self._in_real: np.ndarray = np.zeros(0)
        self._out_real: np.ndarray = np.zeros(0)
        self._in_other: list[tuple[Variable, int]] = []
        self._out_other: list[tuple[Variable, int]] = []
        self._in_other_buf: np.ndarray = np.zeros(0)
        self._in_arrays: list[tuple[Variable, list[tuple[int, int]]]] = []
        self._out_arrays: list[tuple[Variable, list[tuple[int, int]]]] = []
        self._terminated = False
        self._freed = False
        self._dead = False
        self.internal_events = 0  # FMI 3.0 CS: events the FMU reported it handled inside doStep

    # -- errors ------------------------------------------------------------
    def _fail(self, function: str, status: int | str, variable: str | None = None,
              message: str | None = None) -> StepError:
        sname = status if isinstance(status, str) else _status_name(status)
        if sname == "fatal":
            # FMI allows no further call after fatal; freeing such a pythonfmu
            # instance was seen to corrupt the heap, so it is left alone.
            self._dead = True
        return StepError(
            message or f"returned status '{sname}'",
            component=self.name, function=function, time=self.time,
            variable=variable, status=sname, log=list(self.log),
        )

    def _guard(self, function: str, call, *args, variable: str | None = None):
        try:
            return call(*args)
        except FMICallException as exc:
            raise self._fail(exc.function or function, exc.status, variable) from None
        except StepError:
            raise
        except Exception as exc:  # fmpy raises plain Exception for failed instantiation
            raise self._fail(function, "error", variable, str(exc)) from None

    def _on_log(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = (message or b"").decode("utf-8", "replace").strip()
        cat = (category or b"").decode("utf-8", "replace")
        self.log.append(f"[{_status_name(status)}{'/' + cat if cat else ''}] {text}")

    # -- life cycle (implemented per FMI version) --------------------------
    def instantiate(self) -> None:
        """Load the binary and create the instance."""
        raise NotImplementedError

    def enter_initialization(self, start: float, stop: float | None) -> None:
        """Set up the experiment and enter initialization mode."""
        raise NotImplementedError

    def exit_initialization(self) -> None:
        """Leave initialization mode."""
        self._guard(self._fn("ExitInitializationMode"), self._fmu.exitInitializationMode)

    def terminate(self) -> None:
        """Terminate the instance (errors while terminating are ignored)."""
        if self._fmu is not None and not self._terminated and not self._dead:
            self._terminated = True
            try:
                self._fmu.terminate()
            except Exception:
                pass

    def free(self) -> None:
        """Free the instance and unload the binary."""
        if self._fmu is not None and not self._freed and not self._dead:
            self._freed = True
            try:
                self._fmu.freeInstance()
            except Exception:
                pass

    def _fn(self, short: str) -> str:
        return ("fmi2" if self.desc.major == 2 else "fmi3") + short

    # -- values by name (set-up, events) ------------------------------------
    def _typed(self, var: Variable, values: list) -> list:
        """Values converted to the variable's type; refused when they do not fit."""
        if var.type in ("Real", "Float64", "Float32"):
            return [float(v) for v in values]
        if var.type == "Boolean":
            return [bool(v) for v in values]
        if var.type == "String":
            return [str(v) for v in values]
        out = []
        lo, hi = INTEGER_RANGES.get(var.type, INTEGER_RANGES["Int64" if self.desc.major == 3 else "Int32"])
        for v in values:
            if isinstance(v, (float, np.floating)):
                if not float(v).is_integer():
                    raise self._fail("set", "error", var.name, f"{v!r} is not a whole number; {var.type} needs one")
                v = int(v)
            v = int(v)
            if not lo <= v <= hi:
                raise self._fail("set", "error", var.name, f"{v} is outside the range of {var.type} [{lo}, {hi}]")
            out.append(v)
        return out

    def set_value(self, var: Variable, value) -> None:
        """Set one variable (any type; an array from a list) by its description.

        Raises
        ------
        StepError
            If the FMU refuses it, or the value does not fit the type (an
            integer out of range, a fraction for an integer, a list of the
            wrong length for an array).
        """
        if var.base:  # one element of an FMI 3.0 array: read, change, write back
            base = self.desc.by_name[var.base]
            values = list(self.get_value(base))
            values[var.element] = value
            self.set_value(base, values)
            return
        setters = _FMI2_SETTERS if self.desc.major == 2 else _FMI3_SETTERS
        if var.type not in setters:
            raise self._fail("set", "error", var.name, f"variables of type {var.type} cannot be set")
        meth = getattr(self._fmu, setters[var.type])
        values = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
        if len(values) != var.size:
            raise self._fail("set", "error", var.name, f"{var.name} has {var.size} elements, {len(values)} values given")
        values = self._typed(var, values)
        self._guard(self._fn("S" + setters[var.type][1:]), meth, [var.vr], values, variable=var.name)

    def get_value(self, var: Variable):
        """Get one variable (any type; a list for an array) by its description."""
        if var.base:
            return self.get_value(self.desc.by_name[var.base])[var.element]
        getters = _FMI2_GETTERS if self.desc.major == 2 else _FMI3_GETTERS
        meth = getattr(self._fmu, getters[var.type])
        if self.desc.major == 3 and var.shape:
            vals = self._guard(self._fn("G" + getters[var.type][1:]), meth, [var.vr], var.size, variable=var.name)
            return vals
        vals = self._guard(self._fn("G" + getters[var.type][1:]), meth, [var.vr], variable=var.name)
        return vals[0]

    # -- hot path ------------------------------------------------------------
    def bind(self, inputs: Sequence[Variable], in_buffer: np.ndarray,
             outputs: Sequence[Variable], out_buffer: np.ndarray) -> None:
        """Bind the connected inputs and recorded/connected outputs to buffers.

        Parameters
        ----------
        inputs, outputs : sequence of Variable
            Numeric variables, in buffer order.
        in_buffer, out_buffer : ndarray of float64
            Contiguous buffers (views are fine) with one entry per variable.
            Outputs are written into ``out_buffer`` by :meth:`get_outputs`;
            inputs are read from ``in_buffer`` by :meth:`set_inputs`.
        """
        assert in_buffer.dtype == np.float64 and in_buffer.flags.c_contiguous
        assert out_buffer.dtype == np.float64 and out_buffer.flags.c_contiguous
        self._in_buffer, self._out_buffer = in_buffer, out_buffer

        def hot(v: Variable) -> bool:  # a Float64 scalar: one value reference, one double
            return v.type in ("Real", "Float64") and not v.base and not v.shape

        def arrays(pairs):
            grouped: dict[str, list[tuple[int, int]]] = {}
            for v, i in pairs:
                grouped.setdefault(v.base, []).append((v.element, i))
            return [(self.desc.by_name[b], p) for b, p in grouped.items()]

        real_in = [(v, i) for i, v in enumerate(inputs) if hot(v)]
        real_out = [(v, i) for i, v in enumerate(outputs) if hot(v)]
        def flag(v: Variable) -> bool:  # a scalar Boolean: read in one call for all of them
            return v.type == "Boolean" and not v.base and not v.shape

        self._in_other = [(v, i) for i, v in enumerate(inputs) if not hot(v) and not v.base]
        self._out_other = [(v, i) for i, v in enumerate(outputs) if not hot(v) and not v.base and not flag(v)]
        out_flags = [(v, i) for i, v in enumerate(outputs) if flag(v)]
        self._in_arrays = arrays((v, i) for i, v in enumerate(inputs) if v.base)
        self._out_arrays = arrays((v, i) for i, v in enumerate(outputs) if v.base)
        # Real values travel through contiguous scratch arrays when the real
        # variables are not the whole buffer; otherwise the buffer itself is used.
        self._in_real_idx = np.array([i for _, i in real_in], dtype=np.intp)
        self._out_real_idx = np.array([i for _, i in real_out], dtype=np.intp)
        self._in_direct = len(real_in) == len(inputs)
        self._out_direct = len(real_out) == len(outputs)
        self._in_real = in_buffer if self._in_direct else np.zeros(len(real_in))
        self._out_real = out_buffer if self._out_direct else np.zeros(len(real_out))
        vr_t = ctypes.c_uint32
        self._in_vr = (vr_t * len(real_in))(*[v.vr for v, _ in real_in])
        self._out_vr = (vr_t * len(real_out))(*[v.vr for v, _ in real_out])
        self._n_in, self._n_out = len(real_in), len(real_out)
        dptr = ctypes.POINTER(ctypes.c_double)
        self._in_ptr = self._in_real.ctypes.data_as(dptr)
        self._out_ptr = self._out_real.ctypes.data_as(dptr)
        self._in_names = [v.name for v, _ in real_in]
        self._out_names = [v.name for v, _ in real_out]
        self._bind_hot()
        self._bind_flags(out_flags)

    def _bind_flags(self, out_flags: list[tuple[Variable, int]]) -> None:
        """``fmi2GetBoolean``/``fmi3GetBoolean`` bound for the scalar Boolean outputs, in one call."""
        self._n_flags = len(out_flags)
        if not out_flags:
            return
        major = self.desc.major
        element = ctypes.c_int if major == 2 else ctypes.c_bool  # fmi2Boolean is an int, fmi3Boolean a bool
        self._flag_values = (element * len(out_flags))()
        self._flag_vr = (ctypes.c_uint32 * len(out_flags))(*[v.vr for v, _ in out_flags])
        self._flag_idx = [i for _, i in out_flags]
        self._flag_names = [v.name for v, _ in out_flags]
        self._flag_fn = "fmi2GetBoolean" if major == 2 else "fmi3GetBoolean"
        self._get_flags = self._fmu._functions[self._flag_fn]
        self._flag_extra = () if major == 2 else (len(out_flags),)

    def _bind_hot(self) -> None:
        raise NotImplementedError

    def set_inputs(self) -> None:
        """Pass the bound input buffer to the FMU."""
        if not self._in_direct:
            self._in_real[:] = self._in_buffer[self._in_real_idx]
            for var, i in self._in_other:
                self.set_value(var, self._in_buffer[i])
            for base, pairs in self._in_arrays:
                values = list(self.get_value(base))
                for element, i in pairs:
                    values[element] = self._in_buffer[i]
                self.set_value(base, values)
        if self._n_in:
            st = self._set_real(self._comp, self._in_vr, self._n_in, self._in_ptr, *self._set_extra)
            if st > _WARNING:
                raise self._fail(self._fn("SetReal" if self.desc.major == 2 else "SetFloat64"), st,
                                 ", ".join(self._in_names[:6]))

    def get_outputs(self) -> None:
        """Read the bound outputs from the FMU into the output buffer."""
        if self._n_out:
            st = self._get_real(self._comp, self._out_vr, self._n_out, self._out_ptr, *self._get_extra)
            if st > _WARNING:
                raise self._fail(self._fn("GetReal" if self.desc.major == 2 else "GetFloat64"), st,
                                 ", ".join(self._out_names[:6]))
        if not self._out_direct:
            self._out_buffer[self._out_real_idx] = self._out_real
            if self._n_flags:
                st = self._get_flags(self._comp, self._flag_vr, self._n_flags, self._flag_values, *self._flag_extra)
                if st > _WARNING:
                    raise self._fail(self._flag_fn, st, ", ".join(self._flag_names[:6]))
                out = self._out_buffer
                for i, value in zip(self._flag_idx, self._flag_values):
                    out[i] = 1.0 if value else 0.0
            for var, i in self._out_other:
                v = self.get_value(var)
                self._out_buffer[i] = float(v)
            for base, pairs in self._out_arrays:
                values = self.get_value(base)
                for element, i in pairs:
                    self._out_buffer[i] = float(values[element])

    def do_step(self, t: float, h: float, may_roll_back: bool = False) -> bool:
        """Advance from ``t`` by ``h`` seconds.

        Parameters
        ----------
        t, h : float
            Communication point and step size, s.
        may_roll_back : bool
            Tell the FMU that its state may be restored to before ``t``
            (``noSetFMUStatePriorToCurrentPoint = false``).

        Returns
        -------
        bool
            ``True`` when the FMU asks to terminate the simulation.
        """
        raise NotImplementedError

    def directional_derivative(self, unknowns: Sequence[Variable], knowns: Sequence[Variable],
                               seed: Sequence[float]) -> list[float]:
        """``(d unknowns / d knowns) @ seed`` from the FMU (``providesDirectionalDerivative``)."""
        fn = self._fn("GetDirectionalDerivative")
        return self._guard(fn, self._fmu.getDirectionalDerivative,
                           [v.vr for v in unknowns], [v.vr for v in knowns], list(seed))

    # -- state ---------------------------------------------------------------
    def get_state(self):
        """Save the FMU state (``getFMUstate``)."""
        return self._guard(self._fn("GetFMUstate" if self.desc.major == 2 else "GetFMUState"), self._fmu.getFMUState)

    def set_state(self, state) -> None:
        """Restore a saved FMU state."""
        self._guard(self._fn("SetFMUstate" if self.desc.major == 2 else "SetFMUState"), self._fmu.setFMUState, state)

    def free_state(self, state) -> None:
        """Free a saved FMU state."""
        self._guard(self._fn("FreeFMUstate" if self.desc.major == 2 else "FreeFMUState"), self._fmu.freeFMUState, state)

    def serialize_state(self) -> bytes:
        """The present FMU state as bytes (``getFMUstate`` + ``serializeFMUstate``; ``canSerializeFMUstate``)."""
        state = self.get_state()
        try:
            fn = self._fn("SerializeFMUstate" if self.desc.major == 2 else "SerializeFMUState")
            return bytes(self._guard(fn, self._fmu.serializeFMUState if self.desc.major == 3
                                     else self._fmu.serializeFMUstate, state))
        finally:
            self.free_state(state)


def load_binary(slave: Slave, fmu_class) -> None:
    """Load the FMU's binary as ``fmu_class`` (an fmpy FMU2/FMU3 Slave or Model) into ``slave._fmu``."""
    d = slave.desc
    try:
        slave._fmu = fmu_class(guid=d.guid, unzipDirectory=str(d.unzip_dir),
                               modelIdentifier=d.model_identifier, instanceName=slave.name)
    except Exception as exc:
        raise FmuError(f"cannot load the binary: {exc}", str(d.path), slave.name) from None


def fmi3_logger(slave: Slave):
    """The FMI 3.0 log callback that hands the FMU's messages to ``slave.log``."""
    def logger(env, status, category, message):
        slave._on_log(status, category, message)
    return logger


def instantiate_fmi2(slave: Slave, fmu_class) -> None:
    """Load an FMI 2.0 binary as ``fmu_class`` (fmpy's FMU2Slave or FMU2Model) and instantiate it.

    The FMU's log messages go to ``slave.log`` (logging on: the messages
    that explain a failure are often sent only then).
    """
    load_binary(slave, fmu_class)

    def logger(env, instance, status, category, message):
        slave._on_log(status, category, message)

    slave._callbacks = fmi2CallbackFunctions()  # kept: the FMU calls back through it
    slave._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    slave._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    slave._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    slave._guard("fmi2Instantiate", slave._fmu.instantiate, False, slave._callbacks, True)


class _Slave2(Slave):
    def instantiate(self) -> None:
        instantiate_fmi2(self, FMU2Slave)

    def enter_initialization(self, start: float, stop: float | None) -> None:
        self.time = start
        self._guard("fmi2SetupExperiment", self._fmu.setupExperiment, None, start, stop)
        self._guard("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)

    def _bind_hot(self) -> None:
        f = self._fmu._functions
        self._comp = self._fmu.component
        self._set_real, self._get_real = f["fmi2SetReal"], f["fmi2GetReal"]
        self._set_extra = self._get_extra = ()
        self._do_step = f["fmi2DoStep"]

    def do_step(self, t: float, h: float, may_roll_back: bool = False) -> bool:
        self.time = t
        st = self._do_step(self._comp, t, h, 0 if may_roll_back else 1)
        if st > _WARNING:
            if st == _DISCARD:
                raise self._fail("fmi2DoStep", st, message="discarded the step (it could not complete it)")
            raise self._fail("fmi2DoStep", st)
        self.time = t + h
        return False


class _Slave3(Slave):
    def instantiate(self) -> None:
        load_binary(self, FMU3Slave)
        self._guard("fmi3InstantiateCoSimulation", self._fmu.instantiate, False, True, False, False,
                    fmi3_logger(self))

    def enter_initialization(self, start: float, stop: float | None) -> None:
        self.time = start
        self._guard("fmi3EnterInitializationMode", self._fmu.enterInitializationMode, None, start, stop)

    def _bind_hot(self) -> None:
        f = self._fmu._functions
        self._comp = self._fmu.component
        self._set_real, self._get_real = f["fmi3SetFloat64"], f["fmi3GetFloat64"]
        self._set_extra = (self._n_in,)
        self._get_extra = (self._n_out,)
        self._do_step = f["fmi3DoStep"]
        self._event = ctypes.c_bool()
        self._terminate_flag = ctypes.c_bool()
        self._early = ctypes.c_bool()
        self._last_t = ctypes.c_double()
        self._flag_refs = (ctypes.byref(self._event), ctypes.byref(self._terminate_flag),
                           ctypes.byref(self._early), ctypes.byref(self._last_t))

    def do_step(self, t: float, h: float, may_roll_back: bool = False) -> bool:
        self.time = t
        st = self._do_step(self._comp, t, h, not may_roll_back, *self._flag_refs)
        if st > _WARNING:
            if st == _DISCARD:
                raise self._fail("fmi3DoStep", st, message="discarded the step (it could not complete it)")
            raise self._fail("fmi3DoStep", st)
        if self._early.value:
            # early return was not allowed at instantiation: the FMU misbehaves
            raise self._fail("fmi3DoStep", "error", message=(
                f"returned early at t={self._last_t.value:.9g} s although early return was not allowed"))
        if self._event.value:
            # eventModeUsed = false: the FMU handled the event inside the step and says so
            self.internal_events += 1
            if self.internal_events <= 3:
                self.log.append(f"[info] handled an event inside fmi3DoStep from t={t:.9g} s")
        self.time = t + h
        return bool(self._terminate_flag.value)


def create_slave(desc: FmuDescription, name: str) -> Slave:
    """Create (not yet instantiate) a slave for the interface the description uses.

    ``desc.interface`` is ``"co-simulation"`` or ``"model-exchange"``
    (:meth:`FmuDescription.using`); a model-exchange slave integrates the FMU
    with CVode (:mod:`cosim.fmi.model_exchange`).

    Raises
    ------
    FmuError
        If the FMU lacks the interface.
    """
    if desc.interface == "model-exchange":
        from .model_exchange import create_model_exchange_slave

        return create_model_exchange_slave(desc, name)
    if not desc.has_co_simulation:
        raise FmuError("the FMU offers model exchange only; this orchestrator runs co-simulation FMUs",
                       str(desc.path), name)
    return _Slave2(desc, name) if desc.major == 2 else _Slave3(desc, name)
