"""Fast get/set of FMU variables for pythonfmu slaves, planned once per list of value references.

pythonfmu's ``Fmi2Slave.get_real(vrs)`` loops in Python over the value
references: a dictionary look-up, an ``isinstance`` check and a getter call
per scalar. A co-simulation master asks for the same references at every
step, so :class:`FastExchangeMixin` builds a plan the first time it sees a
list of references and serves later calls from it:

* a variable registered with :meth:`FastExchangeMixin.register_real_array`
  (``name[1]`` .. ``name[n]``, backed by a float64 numpy array) is read with
  one ``tolist()`` per backing array, written with an item assignment per
  element; the array is looked up through its source at every call, so a
  core rebuilt in ``exit_initialization_mode`` or restored from an FMU
  state is seen at once;
* any other variable is read and written through its ``getter`` and
  ``setter``, looked up at every call (a wrapper may replace them).

The values are those of the plain pythonfmu path, of the same types (Python
``float``, ``int``, ``bool``). A request the plan builder cannot serve (an
unknown reference, a variable of another type, one without a setter, values
and references of different lengths) goes to the plain path, which raises the
same error it always did. Strings always take the plain path.

List the mixin first among the bases: ``class Plant(FastExchangeMixin,
CoreStateMixin, Fmi2Slave)``. The getter and setter that
:meth:`~FastExchangeMixin.register_real_array` installs serve the plain path
(``getFMUstate``, start values at build time). A variable whose installed
getter or setter was replaced goes through the replacement, but only in plans
made afterwards: replace them, if at all, before the first get or set.
"""

from __future__ import annotations

from operator import attrgetter, itemgetter
from typing import Any, Callable, Sequence, Union

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Integer, Real

__all__ = ["FastExchangeMixin", "ArraySource"]

ArraySource = Union[str, Callable[[Any], np.ndarray]]
"""Where an array's values live: an attribute path of the slave (``"_core.q"``) or ``f(slave)``."""

_MAX_PLANS = 64
"""Plans kept per FMI function; a master uses a handful, anything beyond is dropped."""
_WHOLE_ARRAY = 32
"""Arrays up to this length are read whole (``tolist``), longer ones by index."""
_SETTABLE = (Fmi2Causality.input, Fmi2Causality.parameter)


class _Binding:
    """One array of variables: its source and what to call after writing to it."""

    __slots__ = ("fetch", "on_write", "accessors")

    def __init__(self, fetch: Callable[[Any], np.ndarray], on_write: Callable[[Any], None] | None) -> None:
        self.fetch = fetch
        self.on_write = on_write
        self.accessors: dict[int, tuple] = {}  # value reference -> (getter, setter) installed on the variable


class FastExchangeMixin:
    """Planned ``get_real``/``set_real`` (and Integer, Boolean) for a pythonfmu ``Fmi2Slave``."""

    def __init__(self, **kwargs) -> None:
        # before the bases' __init__, which may register arrays
        self._array_elements: dict[int, tuple[_Binding, int]] = {}  # value reference -> (binding, index)
        # per variable type: tuple of value references -> plan
        self._get_plans: dict[type, dict[tuple, Callable]] = {Real: {}, Integer: {}, Boolean: {}}
        self._set_plans: dict[type, dict[tuple, Callable]] = {Real: {}, Integer: {}, Boolean: {}}
        super().__init__(**kwargs)

    # ----------------------------------------------------------- registration
    def register_real_array(
        self,
        name: str,
        source: ArraySource,
        descriptions: Sequence[str],
        on_write: Callable[[Any], None] | None = None,
        **fields,
    ) -> list[int]:
        """Register ``name[1]`` .. ``name[n]`` as Real variables backed by a numpy array.

        Parameters
        ----------
        name
            Base name of the array signal.
        source
            The backing 1-D float64 array, looked up at every get and set: an
            attribute path of the slave (``"_core.q"``) or a function of the
            slave returning the array. Element ``i`` of the array is
            ``name[i + 1]``. The array may be replaced by another of the same
            length at any time.
        descriptions
            One description per element; their number is the array length.
        on_write
            Called with the slave after values were written to the array (an
            idempotent hook, e.g. to mark derived outputs stale).
        **fields
            Further fields of every :class:`pythonfmu.Real` (causality,
            variability, initial, start). Inputs and parameters get a setter.

        Returns
        -------
        list of int
            The value references, in element order.

        Raises
        ------
        TypeError
            The source does not give a 1-D float64 numpy array now, or the
            fields include a getter or setter.
        """
        if "getter" in fields or "setter" in fields:
            raise TypeError(f"{name}: register_real_array installs the getter and setter itself")
        fetch = attrgetter(source) if isinstance(source, str) else source
        array = fetch(self)
        if not (isinstance(array, np.ndarray) and array.dtype == np.float64 and array.ndim == 1):
            raise TypeError(f"{name}: the source must give a 1-D float64 numpy array, got {array!r}")
        if len(array) != len(descriptions):
            raise TypeError(f"{name}: {len(descriptions)} descriptions for an array of {len(array)} elements")
        binding = _Binding(fetch, on_write)
        settable = fields.get("causality") in _SETTABLE
        references = []
        for index, description in enumerate(descriptions):
            getter = self._element_getter(fetch, index)
            setter = self._element_setter(fetch, index, on_write) if settable else None
            variable = Real(f"{name}[{index + 1}]", description=description, getter=getter, setter=setter, **fields)
            self.register_variable(variable)
            reference = variable.value_reference
            binding.accessors[reference] = (getter, setter)
            self._array_elements[reference] = (binding, index)
            references.append(reference)
        return references

    def _element_getter(self, fetch: Callable, index: int) -> Callable[[], float]:
        return lambda: float(fetch(self)[index])

    def _element_setter(self, fetch: Callable, index: int, on_write: Callable | None) -> Callable[[float], None]:
        def setter(value: float) -> None:
            fetch(self)[index] = value
            if on_write is not None:
                on_write(self)
        return setter

    # ---------------------------------------------------------------- getting
    def get_real(self, vrs: list[int]) -> list[float]:
        plan = self._get_plans[Real].get(tuple(vrs)) or self._plan_get(vrs, Real, float)
        return super().get_real(vrs) if plan is None else plan()

    def get_integer(self, vrs: list[int]) -> list[int]:
        plan = self._get_plans[Integer].get(tuple(vrs)) or self._plan_get(vrs, Integer, int)
        return super().get_integer(vrs) if plan is None else plan()

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        plan = self._get_plans[Boolean].get(tuple(vrs)) or self._plan_get(vrs, Boolean, bool)
        return super().get_boolean(vrs) if plan is None else plan()

    def _plan_get(self, vrs: list[int], kind: type, convert: type) -> Callable[[], list] | None:
        """A function returning the values of ``vrs``, or None to take the plain path.

        The values are gathered into one flat list (the getter-read variables
        first, then each backing array) and picked from it in request order.
        """
        key = tuple(vrs)
        variables = [self.vars.get(vr) for vr in key]
        if not key or not all(isinstance(var, kind) for var in variables):
            return None
        scalars: list = []                      # variables read through their getter
        arrays: dict[_Binding, list[int]] = {}  # indices read from each backing array
        for vr, var in zip(key, variables):
            binding, index = self._bound_element(vr, var, kind, writing=False)
            if binding is None:
                if var not in scalars:
                    scalars.append(var)
            elif index not in arrays.setdefault(binding, []):
                arrays[binding].append(index)
        reads = []     # (fetch, None: the whole array, or the indices read)
        offsets = {}   # binding -> (position of its first value in the flat list, indices read or None)
        flat_length = len(scalars)
        for binding, indices in arrays.items():
            length = len(binding.fetch(self))
            whole = length <= _WHOLE_ARRAY
            reads.append((binding.fetch, None if whole else np.array(indices, dtype=np.intp)))
            offsets[binding] = (flat_length, None if whole else indices)
            flat_length += length if whole else len(indices)
        order = []
        for vr, var in zip(key, variables):
            binding, index = self._bound_element(vr, var, kind, writing=False)
            if binding is None:
                order.append(scalars.index(var))
            else:
                offset, indices = offsets[binding]
                order.append(offset + (index if indices is None else indices.index(index)))
        scalars, reads = tuple(scalars), tuple(reads)
        if order == list(range(flat_length)):
            pick = None
        elif len(order) == 1:
            pick = lambda flat, i=order[0]: (flat[i],)  # noqa: E731 (itemgetter of one index gives no tuple)
        else:
            pick = itemgetter(*order)

        if not reads and pick is None:
            def serve() -> list:
                return [convert(var.getter()) for var in scalars]
        else:
            def serve() -> list:
                flat = [convert(var.getter()) for var in scalars]
                for fetch, indices in reads:
                    flat += fetch(self).tolist() if indices is None else fetch(self)[indices].tolist()
                if len(flat) != flat_length:  # a backing array changed its length: plan anew
                    self._get_plans[kind].pop(key, None)
                    return getattr(self, _GETTERS[kind])(list(key))
                return flat if pick is None else list(pick(flat))

        self._keep(self._get_plans[kind], key, serve)
        return serve

    def _bound_element(self, vr: int, var, kind: type, writing: bool) -> tuple[_Binding | None, int]:
        """The backing array and index of a variable read (written) through one, else (None, -1).

        A variable whose getter (setter) was replaced since registration goes through it instead.
        """
        element = self._array_elements.get(vr) if kind is Real else None
        if element is None or element[0].accessors[vr][writing] is not (var.setter if writing else var.getter):
            return None, -1
        return element

    # ---------------------------------------------------------------- setting
    def set_real(self, vrs: list[int], values: list[float]) -> None:
        plan = self._set_plans[Real].get(tuple(vrs)) or self._plan_set(vrs, values, Real)
        if plan is None or len(values) != len(vrs):
            super().set_real(vrs, values)
        else:
            plan(values)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        plan = self._set_plans[Integer].get(tuple(vrs)) or self._plan_set(vrs, values, Integer)
        if plan is None or len(values) != len(vrs):
            super().set_integer(vrs, values)
        else:
            plan(values)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        plan = self._set_plans[Boolean].get(tuple(vrs)) or self._plan_set(vrs, values, Boolean)
        if plan is None or len(values) != len(vrs):
            super().set_boolean(vrs, values)
        else:
            plan(values)

    def _plan_set(self, vrs: list[int], values: list, kind: type) -> Callable[[list], None] | None:
        """A function writing ``values`` to ``vrs`` in request order, or None to take the plain path.

        Consecutive references into one backing array form one run: the array
        is fetched once and its ``on_write`` hook called once after the run.
        """
        key = tuple(vrs)
        variables = [self.vars.get(vr) for vr in key]
        if (not key or len(values) != len(key)
                or not all(isinstance(var, kind) and var.setter is not None for var in variables)):
            return None
        runs: list = []  # (variable, None, position) or (None, binding, ((index, position), ...))
        for position, (vr, var) in enumerate(zip(key, variables)):
            binding, index = self._bound_element(vr, var, kind, writing=True)
            if binding is None:
                runs.append((var, None, position))
            elif runs and runs[-1][1] is binding:
                runs[-1][2].append((index, position))
            else:
                runs.append((None, binding, [(index, position)]))
        runs = tuple((var, binding, tuple(pairs) if binding is not None else pairs)
                     for var, binding, pairs in runs)

        def serve(values: list) -> None:
            for var, binding, pairs in runs:
                if binding is None:
                    var.setter(values[pairs])
                    continue
                array = binding.fetch(self)
                for index, position in pairs:
                    array[index] = values[position]
                if binding.on_write is not None:
                    binding.on_write(self)

        self._keep(self._set_plans[kind], key, serve)
        return serve

    @staticmethod
    def _keep(plans: dict, key: tuple, plan: Callable) -> None:
        if len(plans) >= _MAX_PLANS:
            plans.clear()
        plans[key] = plan


_GETTERS = {Real: "get_real", Integer: "get_integer", Boolean: "get_boolean"}
