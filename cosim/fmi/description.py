"""What we need to know of an FMU, read from its model description.

:func:`load_fmu` checks the archive, extracts it (cached by content), parses
``modelDescription.xml`` with fmpy and returns a frozen
:class:`FmuDescription`: FMI version, identifiers, variables with causality,
type, unit and start value, direct-feedthrough dependencies and capability
flags.  Parsed descriptions are cached in memory per FMU content, so a
scenario with 200 instances of one FMU parses it once.

An FMI 3.0 array variable ``q`` of known size is described twice: as itself
(``shape`` set, one value reference for all elements) and as one element
variable per entry, ``q[1]``..``q[n]`` (``q[i,j]`` for more dimensions,
row-major, 1-based), whose ``base`` and ``element`` say where they live.  A
scenario connects and records elements; it may set a whole array as a list.

A description also says which interface its slaves use
(:meth:`FmuDescription.using`): co-simulation when the FMU has it, else model
exchange, integrated by :mod:`cosim.fmi.model_exchange`.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass, field
from pathlib import Path

import fmpy
from fmpy.model_description import read_model_description

from ..errors import FmuError
from .archive import extract, file_digest
from .units import KNOWN_UNITS, Unit

__all__ = ["Variable", "FmuDescription", "ModelExchangeInfo", "INTERFACES", "INTEGER_RANGES", "load_fmu",
           "binary_platform", "Check", "Need", "swap_checklist"]

_REAL_TYPES = {"Real", "Float64", "Float32"}
_INT_TYPES = {"Integer", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Enumeration"}

INTERFACES = ("co-simulation", "model-exchange")
"""Interfaces a component may use (the scenario key ``interface``)."""

INTEGER_RANGES: dict[str, tuple[int, int]] = {
    "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1),
    "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1), "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1),
    "Integer": (-2**31, 2**31 - 1),
}
"""Values an integer variable can hold, by type (FMI 2.0 ``Integer`` is 32 bits)."""


@dataclass(frozen=True)
class Variable:
    """A scalar (or, in FMI 3.0, array) variable of an FMU."""

    name: str
    vr: int
    type: str
    causality: str
    variability: str
    initial: str | None = None
    start: object = None
    unit: Unit | None = None
    description: str = ""
    shape: tuple[int, ...] = ()
    nominal: float | None = None  # declared scale of the value (FMI ``nominal``)
    base: str = ""  # an element of an FMI 3.0 array: the array's name ...
    element: int | None = None  # ... and the 0-based flat index in it

    @property
    def is_array(self) -> bool:
        """Whether the variable is an FMI 3.0 array (set as a whole, recorded by element)."""
        return bool(self.shape)

    @property
    def size(self) -> int:
        """Number of values: the product of the dimensions (1 for a scalar)."""
        n = 1
        for d in self.shape:
            n *= max(d, 1)
        return n

    @property
    def is_real(self) -> bool:
        """Whether the variable is a floating-point number."""
        return self.type in _REAL_TYPES

    @property
    def is_numeric(self) -> bool:
        """Whether the value can be recorded and connected as a number."""
        return self.type in _REAL_TYPES or self.type in _INT_TYPES or self.type == "Boolean"

    @property
    def unit_name(self) -> str:
        """Unit name, or an empty string."""
        return self.unit.name if self.unit else ""


@dataclass(frozen=True)
class ModelExchangeInfo:
    """What running the model-exchange interface needs.

    Attributes
    ----------
    identifier : str
        ``modelIdentifier`` of the ``<ModelExchange>`` element.
    n_states, n_event_indicators : int
        Continuous states and event indicators.
    needs_completed_integrator_step : bool
        ``fmi*CompletedIntegratorStep`` must be called after each step.
    can_get_set_state, provides_directional_derivative : bool
        Capability flags of the ``<ModelExchange>`` element.
    """

    identifier: str
    n_states: int
    n_event_indicators: int
    needs_completed_integrator_step: bool
    can_get_set_state: bool
    provides_directional_derivative: bool


@dataclass(frozen=True)
class FmuDescription:
    """The parts of a model description that co-simulation needs.

    The identifier and capability flags (``model_identifier``,
    ``can_get_set_state``, ``provides_directional_derivative``) are those of
    the interface in use (``interface``).
    """

    path: Path
    digest: str
    unzip_dir: Path
    fmi_version: str
    model_name: str
    model_identifier: str
    guid: str
    variables: tuple[Variable, ...]
    dependencies: dict[str, tuple[str, ...] | None]
    can_get_set_state: bool
    provides_directional_derivative: bool
    has_co_simulation: bool
    has_model_exchange: bool
    can_handle_variable_step: bool
    once_per_process: bool = False
    generation_tool: str = ""
    description: str = ""
    by_name: dict[str, Variable] = field(default_factory=dict, repr=False, compare=False)
    model_exchange: ModelExchangeInfo | None = None
    interface: str = "co-simulation"
    tolerance: float = 1e-8  # relative tolerance of the model-exchange integrator
    has_event_mode: bool = False
    might_return_early: bool = False
    can_serialize_state: bool = False

    def using(self, interface: str | None = None, tolerance: float | None = None,
              component: str | None = None) -> "FmuDescription":
        """The description of this FMU as run through one interface.

        Parameters
        ----------
        interface : {"co-simulation", "model-exchange"}, optional
            Default: co-simulation when the FMU has it.
        tolerance : float, optional
            Relative tolerance of the model-exchange integrator (default 1e-8).
        component : str, optional
            Component name, for messages.

        Raises
        ------
        FmuError
            If the FMU lacks that interface or its binary for this platform.
        """
        from dataclasses import replace

        interface = interface or ("co-simulation" if self.has_co_simulation else "model-exchange")
        if interface not in INTERFACES:
            raise FmuError(f"interface must be one of {', '.join(INTERFACES)}, not {interface!r}", str(self.path),
                           component)
        tol = self.tolerance if tolerance is None else float(tolerance)
        if interface == self.interface:
            return self if tol == self.tolerance else replace(self, tolerance=tol, by_name=self.by_name)
        if interface == "co-simulation":
            if not self.has_co_simulation:
                raise FmuError("the FMU offers model exchange only, not co-simulation", str(self.path), component)
            return load_fmu(self.path).using(interface, tol)  # the default description is the CS one
        me = self.model_exchange
        if me is None:
            raise FmuError("the FMU offers co-simulation only, not model exchange", str(self.path), component)
        _check_binary(self.unzip_dir, self.major, me.identifier, str(self.path), component)
        return replace(self, interface=interface, model_identifier=me.identifier,
                       can_get_set_state=me.can_get_set_state,
                       provides_directional_derivative=me.provides_directional_derivative,
                       can_serialize_state=False, tolerance=tol, by_name=self.by_name)

    @property
    def major(self) -> int:
        """FMI major version: 2 or 3."""
        return int(self.fmi_version.split(".")[0])

    def inputs(self) -> list[Variable]:
        """Variables of causality ``input``."""
        return [v for v in self.variables if v.causality == "input"]

    def outputs(self) -> list[Variable]:
        """Variables of causality ``output``."""
        return [v for v in self.variables if v.causality == "output"]

    def feedthrough(self, output: str) -> tuple[str, ...]:
        """Inputs that an output depends on instantaneously.

        An output without a dependency list depends on every input (FMI rule).
        """
        deps = self.dependencies.get(output)
        if deps is None:
            return tuple(v.name for v in self.inputs())
        return deps


def binary_platform(fmi_major: int) -> str:
    """Folder name under ``binaries/`` for this machine."""
    return fmpy.platform if fmi_major < 3 else fmpy.platform_tuple


def _start_value(var) -> object:
    s = var.start
    if s is None:
        return None
    try:
        parts = str(s).split()
        if var.type in _REAL_TYPES:
            values = [float(p) for p in parts]
        elif var.type in _INT_TYPES:
            values = [int(p) for p in parts]
        elif var.type == "Boolean":
            values = [p.lower() in ("true", "1") for p in parts]
        else:
            return s
    except ValueError:
        return s
    return values[0] if len(values) == 1 else values


def _element_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """``q``, (2, 2) -> ``q[1,1]``, ``q[1,2]``, ``q[2,1]``, ``q[2,2]`` (row-major, 1-based)."""
    import itertools

    return [f"{name}[{','.join(str(i + 1) for i in index)}]"
            for index in itertools.product(*(range(d) for d in shape))]


def _with_elements(variables: list[Variable]) -> list[Variable]:
    """Each FMI 3.0 array of known size followed by one variable per element."""
    from dataclasses import replace

    out = []
    for v in variables:
        out.append(v)
        if not v.shape or min(v.shape) < 1:
            continue
        starts = v.start if isinstance(v.start, list) and len(v.start) == v.size else None
        for i, name in enumerate(_element_names(v.name, v.shape)):
            start = starts[i] if starts is not None else (v.start if not isinstance(v.start, list) else None)
            out.append(replace(v, name=name, shape=(), start=start, base=v.name, element=i))
    return out


def _check_binary(unzip_dir: Path, major: int, identifier: str, fmu: str, component: str | None) -> None:
    plat = binary_platform(major)
    lib = unzip_dir / "binaries" / plat / (identifier + fmpy.sharedLibraryExtension)
    if not lib.exists():
        bins = unzip_dir / "binaries"
        have = sorted(p.name for p in bins.iterdir()) if bins.is_dir() else []
        hint = f" (it has: {', '.join(have)})" if have else " (it has no binaries at all)"
        if (unzip_dir / "sources").is_dir():
            hint += "; it ships sources: compile them for this platform first"
        raise FmuError(
            f"no binary for this platform: expected binaries/{plat}/{lib.name}{hint}", fmu, component
        )


def _nominal(var) -> float | None:
    nominal = var.nominal if var.nominal is not None else (
        var.declaredType.nominal if var.declaredType is not None else None)
    try:
        return float(nominal) if nominal is not None else None
    except ValueError:
        return None


def _shape(var) -> tuple[int, ...]:
    dims = []
    for d in getattr(var, "dimensions", None) or []:
        try:
            dims.append(int(d.start))
        except (TypeError, ValueError):
            dims.append(-1)  # size given by a structural parameter
    return tuple(dims)


_cache: dict[str, FmuDescription] = {}
_lock = threading.Lock()


def load_fmu(path: str | os.PathLike, component: str | None = None) -> FmuDescription:
    """Check, extract and describe an FMU.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.
    component : str, optional
        Component name, used in error messages.

    Returns
    -------
    FmuDescription

    Raises
    ------
    FmuError
        One line saying what is wrong: not a zip, no model description,
        malformed XML, unsupported FMI version, no co-simulation or
        model-exchange interface, no binary for this platform.
    """
    path = Path(path).resolve()
    if not path.exists():
        raise FmuError("no such file", str(path), component)
    digest = file_digest(path) if path.is_file() else ""
    with _lock:
        hit = _cache.get(digest)
    if hit is not None:
        if hit.path == path:
            return hit
        return _replace_path(hit, path)
    try:
        unzip_dir = extract(path)
    except FmuError as exc:
        raise FmuError(str(exc).split(": ", 1)[-1] if exc.fmu else str(exc), str(path), component) from None
    try:
        md = read_model_description(str(unzip_dir), validate=False)
    except Exception as exc:  # lxml and fmpy raise many kinds
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FmuError(f"modelDescription.xml cannot be read: {msg}", str(path), component) from None
    desc = _describe(md, path, digest, unzip_dir, component)
    with _lock:
        _cache[digest] = desc
    return desc


def _replace_path(desc: FmuDescription, path: Path) -> FmuDescription:
    from dataclasses import replace

    return replace(desc, path=path, by_name=desc.by_name)


def _describe(md, path: Path, digest: str, unzip_dir: Path, component: str | None) -> FmuDescription:
    fmu = str(path)
    version = str(md.fmiVersion or "")
    if not (version.startswith("2.") or version.startswith("3.")):
        raise FmuError(f"FMI version '{version}' is not supported (2.0 and 3.0 are)", fmu, component)
    cs, me = md.coSimulation, md.modelExchange
    if cs is None and me is None:
        raise FmuError("the FMU offers neither co-simulation nor model exchange", fmu, component)
    iface = cs if cs is not None else me
    identifier = iface.modelIdentifier
    major = int(version[0])
    _check_binary(unzip_dir, major, identifier, fmu, component)

    units = {u.name: Unit.from_fmpy(u) for u in md.unitDefinitions}
    variables = []
    for v in md.modelVariables:
        uname = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        unit = None
        if uname:
            unit = units.get(uname) or KNOWN_UNITS.get(uname) or Unit(uname, defined=False)
        variables.append(
            Variable(
                name=v.name,
                vr=int(v.valueReference),
                type=str(v.type),
                causality=str(v.causality or "local"),
                variability=str(v.variability or "continuous"),
                initial=v.initial,
                start=_start_value(v),
                unit=unit,
                description=v.description or "",
                shape=_shape(v),
                nominal=_nominal(v),
            )
        )
    variables = _with_elements(variables)
    by_name = {v.name: v for v in variables}
    elements = {v.name: [e.name for e in variables if e.base == v.name] for v in variables if v.shape}
    deps: dict[str, tuple[str, ...] | None] = {}
    for u in md.outputs:
        if u.variable is None:
            continue
        deps[u.variable.name] = (
            None
            if u.dependencies is None
            else tuple(n for d in u.dependencies if str(d.causality) == "input"
                       for n in (d.name, *elements.get(d.name, ())))
        )
    for v in variables:
        if v.causality == "output" and v.name not in deps:
            deps[v.name] = deps.get(v.base) if v.base else None
    return FmuDescription(
        path=path,
        digest=digest,
        unzip_dir=unzip_dir,
        fmi_version=version,
        model_name=md.modelName or identifier,
        model_identifier=identifier,
        guid=md.guid if major == 2 else (md.instantiationToken or md.guid),
        variables=tuple(variables),
        dependencies=deps,
        can_get_set_state=bool(iface.canGetAndSetFMUstate),
        provides_directional_derivative=bool(getattr(iface, "providesDirectionalDerivative", False)),
        has_co_simulation=cs is not None,
        has_model_exchange=me is not None,
        can_handle_variable_step=bool(getattr(cs, "canHandleVariableCommunicationStepSize", False)) if cs else False,
        once_per_process=bool(iface.canBeInstantiatedOnlyOncePerProcess),
        generation_tool=md.generationTool or "",
        description=md.description or "",
        by_name=by_name,
        model_exchange=None if me is None else ModelExchangeInfo(
            identifier=me.modelIdentifier,
            n_states=int(md.numberOfContinuousStates or 0),
            n_event_indicators=int(md.numberOfEventIndicators or 0),
            needs_completed_integrator_step=bool(me.needsCompletedIntegratorStep),
            can_get_set_state=bool(me.canGetAndSetFMUstate),
            provides_directional_derivative=bool(getattr(me, "providesDirectionalDerivative", False)),
        ),
        interface="co-simulation" if cs is not None else "model-exchange",
        has_event_mode=bool(getattr(cs, "hasEventMode", False)) if cs else False,
        might_return_early=bool(getattr(cs, "mightReturnEarlyFromDoStep", False)) if cs else False,
        can_serialize_state=bool(getattr(iface, "canSerializeFMUstate", False)),
    )


# -- what a supplier FMU must satisfy to be swapped in ------------------------------


@dataclass(frozen=True)
class Check:
    """One item of a swap checklist: ``status`` is ``"ok"``, ``"warn"``, ``"fail"`` or ``"info"``."""

    status: str
    item: str
    detail: str = ""


@dataclass(frozen=True)
class Need:
    """A variable the replaced block's wiring needs: name, causality and unit (optional)."""

    name: str
    causality: str | None = None
    unit: str | None = None

    @classmethod
    def parse(cls, text: str) -> "Need":
        """``"F_cmd:input:kN"``, ``"F_cmd:input"`` or ``"F_cmd"``.

        Raises
        ------
        ValueError
            For an empty name or an unknown causality.
        """
        name, causality, unit = (text.split(":", 2) + [None, None])[:3]
        if not name:
            raise ValueError(f"--needs {text!r}: write name:causality:unit, e.g. F_cmd:input:kN")
        if causality and causality not in ("input", "output", "parameter", "local", "calculatedParameter",
                                           "structuralParameter"):
            raise ValueError(f"--needs {text!r}: unknown causality {causality!r}")
        return cls(name, causality or None, unit or None)


def _unit_of(name: str) -> Unit:
    return KNOWN_UNITS.get(name) or Unit(name, defined=False)


def swap_checklist(path: str | os.PathLike, needs: tuple[Need, ...] = (),
                   like: str | os.PathLike | None = None) -> list[Check]:
    """What an FMU must satisfy to replace a block, as a checklist.

    Parameters
    ----------
    path : str or Path
        The candidate FMU (a supplier's, a Modelica export).
    needs : tuple of Need
        Variables the scenario will connect or set, with causality and unit.
    like : str or Path, optional
        The FMU it replaces: each of its inputs and outputs should have a
        candidate of the same causality and kind with a convertible unit
        (names may differ; the scenario maps them); one without is a warning.

    Returns
    -------
    list of Check
        In reading order; any ``"fail"`` means the FMU cannot be swapped in
        as it is.
    """
    from fmpy.validation import validate_fmu

    from ..errors import UnitError
    from .units import conversion

    checks: list[Check] = []
    path = Path(path)

    def schema() -> Check:
        try:
            problems = validate_fmu(str(path))
        except Exception as exc:  # fmpy raises many kinds for broken files
            problems = [f"validation could not run: {exc}"]
        return Check("fail" if problems else "ok", "schema and rules (fmpy.validation)",
                     "; ".join(problems) if problems else "no problems")

    try:
        desc = load_fmu(path)
    except FmuError as exc:
        return [Check("fail", "loads", str(exc).split(": ", 1)[-1]), schema()]
    checks.append(Check("ok", f"FMI {desc.fmi_version}", f"model {desc.model_name!r} by "
                                                          f"{desc.generation_tool or 'an unknown tool'}"))
    plat = binary_platform(desc.major)
    if desc.has_co_simulation:
        checks.append(Check("ok", "co-simulation", f"binary for {plat}: {desc.model_identifier}"
                                                   + fmpy.sharedLibraryExtension))
    else:
        checks.append(Check("info", "co-simulation", "not offered"))
    if desc.model_exchange is not None:
        me = desc.model_exchange
        try:
            desc.using("model-exchange")
            checks.append(Check("ok", "model exchange", f"binary for {plat}; {me.n_states} states, "
                                                        f"{me.n_event_indicators} event indicators: integrated "
                                                        f"with CVode ('interface: model-exchange')"))
        except FmuError as exc:
            checks.append(Check("fail" if not desc.has_co_simulation else "warn", "model exchange",
                                str(exc).split(": ", 1)[-1]))
    else:
        checks.append(Check("info", "model exchange", "not offered"))
    checks.append(schema())

    def need_check(need: Need, label: str) -> Check:
        var = desc.by_name.get(need.name)
        if var is None:
            close = [n for n in desc.by_name if n.lower() == need.name.lower()]
            return Check("fail", label, "not found" + (f" (did you mean {close[0]!r}?)" if close else ""))
        what = f"{var.causality}, {var.type}, [{var.unit_name or 'no unit'}]"
        if need.causality and var.causality != need.causality:
            return Check("fail", label, f"is {what}, not {need.causality}")
        if need.unit:
            into = var.causality != "output"  # the scenario's value flows into the FMU
            try:
                gain, offset = (conversion(_unit_of(need.unit), var.unit) if into
                                else conversion(var.unit, _unit_of(need.unit)))
            except UnitError as exc:
                return Check("fail", label, f"is {what}: {exc}")
            if (gain, offset) != (1.0, 0.0):
                flow = f"{need.unit} -> {var.unit_name}" if into else f"{var.unit_name} -> {need.unit}"
                return Check("ok", label, f"is {what}; converted {flow} by x{gain:g}"
                                          + (f" {offset:+g}" if offset else ""))
        return Check("ok", label, f"is {what}")

    for need in needs:
        checks.append(need_check(need, f"needs {need.name}"
                                       + (f" ({need.causality}" + (f", {need.unit})" if need.unit else ")")
                                          if need.causality else "")))
    if like is not None:
        try:
            old = load_fmu(Path(like))
        except FmuError as exc:
            checks.append(Check("fail", "like", f"the replaced FMU cannot be read: {exc}"))
        else:
            for ov in [v for v in old.variables if v.causality in ("input", "output") and not v.is_array]:
                fits = []
                for nv in desc.variables:
                    if nv.causality != ov.causality or nv.is_array or nv.is_real != ov.is_real:
                        continue
                    try:
                        conversion(nv.unit if ov.causality == "output" else ov.unit,
                                   ov.unit if ov.causality == "output" else nv.unit)
                    except UnitError:
                        continue
                    fits.append(f"{nv.name} [{nv.unit_name or '-'}]")
                label = f"replaces {ov.causality} {ov.name} [{ov.unit_name or '-'}]"
                checks.append(Check("ok" if fits else "warn", label,
                                    ("candidates: " + ", ".join(fits[:4])) if fits else
                                    f"no {ov.causality} of this kind with a convertible unit: the wiring must "
                                    f"do without it"))
    state = desc.can_get_set_state or bool(desc.model_exchange and desc.model_exchange.can_get_set_state)
    checks.append(Check("ok" if state else "warn", "state save/restore (canGetAndSetFMUstate)",
                        "yes: algebraic loops, rollback and linearisation work" if state else
                        "no: it cannot sit in an algebraic loop, and linearisation cannot restore it"))
    derivatives = desc.provides_directional_derivative or bool(
        desc.model_exchange and desc.model_exchange.provides_directional_derivative)
    checks.append(Check("ok" if derivatives else "info", "directional derivatives",
                        "provided" if derivatives else "not provided: linearisation uses finite differences"))
    if desc.has_co_simulation:
        checks.append(Check("ok" if desc.can_handle_variable_step else "warn",
                            "variable communication step size",
                            "yes" if desc.can_handle_variable_step else
                            "no: run it at one fixed step (its own component step)"))
        if desc.major == 3:
            checks.append(Check("info", "FMI 3.0 co-simulation flags",
                                f"hasEventMode={str(desc.has_event_mode).lower()}, mightReturnEarlyFromDoStep="
                                f"{str(desc.might_return_early).lower()}: instantiated without event mode and "
                                f"early return (events are handled inside doStep)"))
    undeclared = [n for n, d in desc.dependencies.items() if d is None and not desc.by_name[n].base]
    if undeclared:
        checks.append(Check("warn", "direct feedthrough", f"{len(undeclared)} outputs declare no dependencies "
                                                          f"(read as 'depends on every input'): "
                                                          f"{', '.join(undeclared[:5])}"))
    else:
        checks.append(Check("ok", "direct feedthrough", "declared for every output"))
    if desc.once_per_process:
        checks.append(Check("warn", "instances", "canBeInstantiatedOnlyOncePerProcess: one component per run"))
    return checks
