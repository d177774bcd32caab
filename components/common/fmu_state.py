"""FMU state save/restore that includes a physics core's internal state.

pythonfmu's ``getFMUstate`` saves only registered variables, through their
getters and setters; the integrator state of a physics core (filter states,
RNG state, joint positions held in arrays) would be lost on rollback.  A
wrapper that lists :class:`CoreStateMixin` before ``Fmi2Slave`` gets the
core's state saved beside the variables.  By default the core is
``self._core`` with ``get_state()``/``set_state()``; a wrapper whose core
state needs converting overrides :meth:`_save_core` and :meth:`_restore_core`.

Serialized states (``fmi2SerializeFMUstate``, which pythonfmu writes as JSON)
keep numpy arrays and tuples as such (tagged objects), so that a core state
made of arrays can be serialized without converting it on every save; the
linear analysis rebuilds our FMUs in process from such a state
(:mod:`components.common.core_linearization`).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from typing import Any

import numpy as np

__all__ = ["CoreStateMixin", "state_to_bytes", "state_from_bytes"]

_KEY = "_core_state"
_ARRAY, _TUPLE, _DATACLASS = "__ndarray__", "__tuple__", "__dataclass__"


def _encode(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return {_ARRAY: obj.tolist(), "dtype": obj.dtype.str, "shape": list(obj.shape)}
    if isinstance(obj, tuple):
        return {_TUPLE: [_encode(x) for x in obj]}
    if isinstance(obj, list):
        return [_encode(x) for x in obj]
    if isinstance(obj, dict):
        return {k: _encode(v) for k, v in obj.items()}
    if isinstance(obj, np.generic):
        return obj.item()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        cls = type(obj)
        return {_DATACLASS: f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: _encode(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    return obj


def _decode(obj: Any) -> Any:
    if isinstance(obj, dict):
        if _ARRAY in obj:
            return np.array(obj[_ARRAY], dtype=np.dtype(obj["dtype"])).reshape(obj["shape"])
        if _TUPLE in obj:
            return tuple(_decode(x) for x in obj[_TUPLE])
        if _DATACLASS in obj:
            module, _, name = obj[_DATACLASS].partition(":")
            cls: Any = importlib.import_module(module)
            for part in name.split("."):
                cls = getattr(cls, part)
            if not dataclasses.is_dataclass(cls):
                raise ValueError(f"{obj[_DATACLASS]} in a saved state is not a dataclass")
            return cls(**{k: _decode(v) for k, v in obj["fields"].items()})
        return {k: _decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(x) for x in obj]
    return obj


def state_to_bytes(state: dict) -> bytes:
    """A pythonfmu FMU state (with numpy arrays and tuples anywhere) as JSON bytes."""
    return json.dumps(_encode(state)).encode("utf-8")


def state_from_bytes(data: bytes) -> dict:
    """The state :func:`state_to_bytes` wrote, arrays and tuples restored."""
    return _decode(json.loads(bytes(data).decode("utf-8")))


class CoreStateMixin:
    """Adds ``self._core``'s state to the FMU state of a pythonfmu slave."""

    def _save_core(self):
        core = getattr(self, "_core", None)
        return None if core is None else core.get_state()

    def _restore_core(self, saved) -> None:
        self._core.set_state(saved)

    def _get_fmu_state(self) -> dict:
        state = super()._get_fmu_state()
        saved = self._save_core()
        if saved is not None:
            state[_KEY] = saved
        return state

    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
        return state_to_bytes(state)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict:
        return state_from_bytes(state)

    def _set_fmu_state(self, state: dict) -> None:
        state = dict(state)
        saved = state.pop(_KEY, None)
        super()._set_fmu_state(state)
        if saved is not None and getattr(self, "_core", None) is not None:
            self._restore_core(saved)
