"""Scenario files: YAML in, a checked :class:`Scenario` out.

A scenario says which FMUs take part (``components``), how they are wired
(``connections``), how time runs (``experiment``), what is recorded
(``outputs``) and what happens when (``events``).  Loading is strict: unknown
keys, wrong types, non-finite numbers and malformed connections are all
reported together, each with its file and line.  Only YAML's safe subset is
read (no Python objects), and aliases cannot blow the document up.

This module knows nothing of FMUs; :mod:`cosim.system` resolves the names
against the model descriptions.

Example
-------
.. code-block:: yaml

    experiment: {start: 0.0, stop: 2.0, step: 1.0e-3}
    components:
      lag:  {fmu: lag.fmu, parameters: {a: -2.0}}
      gain: {fmu: gain.fmu, step: 2.0e-3}
      valve: {fmu: valve.fmu, interface: model-exchange, tolerance: 1.0e-8}
    connections:
      - lag.y -> gain.u
      - {from: gain.y, to: valve.u, gain: -1.0, offset: 0.5}
    events:
      - {time: 1.0, set: {gain.k: 3.0}}

A connection is a string ``"a.y -> b.u"`` or a mapping with ``from``, ``to``
and optionally ``gain`` and ``offset``: ``b.u = gain * a.y + offset``, where
``a.y`` is first converted to the unit of ``b.u`` and ``offset`` is in the
unit of ``b.u`` (the order of SSP's ``LinearTransformation``).  A component
may choose its FMU's ``interface`` (``co-simulation``, the default when the
FMU has it, or ``model-exchange``) and the relative ``tolerance`` of the
model-exchange integrator.

A scenario file may also be an SSP package (``.ssp``) or system structure
description (``.ssd``); :mod:`cosim.ssp` reads those.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import Problem, ScenarioError
from .time import to_ns

__all__ = [
    "Experiment",
    "ComponentSpec",
    "ConnectionSpec",
    "EventSpec",
    "ResultsSpec",
    "SupervisorSpec",
    "Scenario",
    "load_scenario",
    "parse_scenario",
    "parse_port",
    "ALGORITHMS",
]

ALGORITHMS = ("gauss-seidel", "jacobi")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_PORT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\.(.+?)\s*$")
_SLICE = re.compile(r"^(.*)\[(\d+):(\d+)\]$")
_MAX_NODES = 2_000_000



class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """The safe loader, with YAML 1.2's floats: ``1e-3`` is a number (YAML 1.1 wants ``1.0e-3``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def yaml_scalar(text: str) -> Any:
    """A value written on the command line, read as a scenario file reads it (numbers, booleans, strings)."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError:
        return text.strip()


@dataclass(frozen=True)
class Experiment:
    """How time runs.

    Attributes
    ----------
    start, stop, step : float
        Start and stop time and base (macro) step, s.
    algorithm : str
        ``"gauss-seidel"`` (default) or ``"jacobi"``.
    loop_tolerance : float
        Relative tolerance of algebraic-loop iterations.
    loop_max_iterations : int
        Iterations allowed per macro step for an algebraic loop.
    init_max_iterations : int
        Sweeps allowed to propagate connected values before the first step.
    """

    start: float
    stop: float
    step: float
    algorithm: str = "gauss-seidel"
    loop_tolerance: float = 1e-10
    loop_max_iterations: int = 50
    init_max_iterations: int = 100

    @property
    def start_ns(self) -> int:
        return to_ns(self.start)

    @property
    def stop_ns(self) -> int:
        return to_ns(self.stop)

    @property
    def step_ns(self) -> int:
        return to_ns(self.step)

    @property
    def n_steps(self) -> int:
        """Number of macro steps from start to stop."""
        return (self.stop_ns - self.start_ns) // self.step_ns


@dataclass(frozen=True)
class ComponentSpec:
    """A component as written in the scenario (not yet resolved)."""

    name: str
    fmu: str
    step: float | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    line: int | None = None
    fmu_line: int | None = None
    parameter_lines: dict[str, int] = field(default_factory=dict)
    isolate: bool = False  # run the FMU in its own process (cosim.isolation)
    timeout: float | None = None  # s, longest call allowed to an isolated FMU
    interface: str | None = None  # "co-simulation" | "model-exchange"; None: the FMU's default
    tolerance: float | None = None  # relative tolerance of the model-exchange integrator


@dataclass(frozen=True)
class ConnectionSpec:
    """One element-wise connection ``src_comp.src_var -> dst_comp.dst_var``.

    ``dst = gain * src + offset`` after ``src`` is converted to the unit of
    ``dst``; ``offset`` is in the unit of ``dst``.
    """

    src_comp: str
    src_var: str
    dst_comp: str
    dst_var: str
    text: str
    line: int | None = None
    gain: float = 1.0
    offset: float = 0.0

    @property
    def src(self) -> str:
        return f"{self.src_comp}.{self.src_var}"

    @property
    def dst(self) -> str:
        return f"{self.dst_comp}.{self.dst_var}"


@dataclass(frozen=True)
class EventSpec:
    """Values set at a given time: ``{comp.var: value}``."""

    time: float
    sets: tuple[tuple[str, str, Any], ...]
    line: int | None = None


@dataclass(frozen=True)
class ResultsSpec:
    """What is written: recorded variables (patterns), decimation, MAT file."""

    outputs: tuple[tuple[str, int | None], ...] | None = None  # (pattern, line); None = every output
    every: int = 1
    mat: bool = False
    report: str | None = None  # "package.module:function", called on the results after the run
    report_line: int | None = None


@dataclass(frozen=True)
class SupervisorSpec:
    """A supervisor of the run: ``use`` names a factory, ``options`` its keyword arguments."""

    use: str  # "package.module:factory"
    options: dict[str, Any] = field(default_factory=dict)
    line: int | None = None


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario, still independent of the FMUs."""

    name: str
    path: Path | None
    experiment: Experiment
    components: dict[str, ComponentSpec]
    connections: tuple[ConnectionSpec, ...]
    events: tuple[EventSpec, ...]
    results: ResultsSpec
    description: str = ""
    supervisors: tuple["SupervisorSpec", ...] = ()

    @property
    def folder(self) -> Path:
        """Folder that relative paths in the scenario are resolved from."""
        return self.path.parent if self.path else Path.cwd()

    @property
    def file(self) -> str:
        return str(self.path) if self.path else "<scenario>"


# -- YAML with line numbers -------------------------------------------------

def compose_yaml(text: str, file: str) -> tuple[Any, dict[tuple, int], list[Problem]]:
    """Plain YAML data with the line of every node, and its duplicate keys.

    Only plain data is constructed (the safe loader: a Python object tag is
    refused), and the node count is capped so that aliases cannot blow the
    document up.

    Parameters
    ----------
    text : str
        The document.
    file : str
        Its file name, for messages.

    Returns
    -------
    tuple
        ``(data, lines, duplicates)``: the data (``None`` for an empty
        document), the 1-based line of every node by its path of keys and
        indices, and a :class:`Problem` per duplicate key.

    Raises
    ------
    ScenarioError
        For a syntax error, a refused tag or a document too large, with the line.
    """
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, {}, []
        lines: dict[tuple, int] = {}
        problems: list[Problem] = []
        count = [0]

        def walk(n, path):
            count[0] += 1
            if count[0] > _MAX_NODES:
                raise ScenarioError(Problem("document too large (alias expansion?)", file))
            lines[path] = n.start_mark.line + 1
            if isinstance(n, yaml.MappingNode):
                seen: dict[str, int] = {}
                for k, v in n.value:
                    key = k.value if isinstance(k, yaml.ScalarNode) else str(k)
                    if key in seen:
                        problems.append(Problem(
                            f"duplicate key '{key}' (first at line {seen[key]})", file, k.start_mark.line + 1))
                    seen[key] = k.start_mark.line + 1
                    walk(v, path + (key,))
            elif isinstance(n, yaml.SequenceNode):
                for i, v in enumerate(n.value):
                    walk(v, path + (i,))

        walk(node, ())
        data = loader.construct_document(node)
        return data, lines, problems
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = mark.line + 1 if mark is not None else None
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if isinstance(exc, yaml.constructor.ConstructorError):
            raise ScenarioError(Problem(f"refused YAML: {what} (only plain data is read, no Python objects)",
                                        file, line)) from None
        raise ScenarioError(Problem(f"YAML syntax error: {what}", file, line)) from None
    finally:
        loader.dispose()


class _Checker:
    """Collects problems while reading the document."""

    def __init__(self, file: str, lines: dict[tuple, int]):
        self.file = file
        self.lines = lines
        self.problems: list[Problem] = []

    def line(self, path: tuple) -> int | None:
        while path and path not in self.lines:
            path = path[:-1]
        return self.lines.get(path)

    def error(self, path: tuple, message: str) -> None:
        self.problems.append(Problem(message, self.file, self.line(path)))

    def mapping(self, value, path: tuple, what: str, allowed: set[str] | None = None) -> dict:
        if value is None:
            return {}
        if not isinstance(value, dict):
            self.error(path, f"{what} must be a mapping, not {type(value).__name__}")
            return {}
        for key in value:
            if not isinstance(key, str):
                self.error(path, f"{what}: key {key!r} must be a string")
        if allowed is not None:
            for key in value:
                if isinstance(key, str) and key not in allowed:
                    self.error(path + (key,), f"unknown key '{key}' in {what} (allowed: {', '.join(sorted(allowed))})")
        return value

    def number(self, value, path: tuple, what: str, positive: bool = False) -> float | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.error(path, f"{what} must be a number, not {value!r}")
            return None
        value = float(value)
        if not math.isfinite(value):
            self.error(path, f"{what} must be finite, not {value}")
            return None
        if positive and value <= 0:
            self.error(path, f"{what} must be positive, not {value:g}")
            return None
        return value


def parse_port(text: str) -> tuple[str, str] | None:
    """Split ``"comp.var"`` into ``("comp", "var")``; ``None`` if malformed."""
    m = _PORT.match(text)
    return (m.group(1), m.group(2)) if m else None


def _expand(var: str) -> list[str] | None:
    """``q[1:3]`` -> ``['q[1]', 'q[2]', 'q[3]']``; a plain name -> ``[name]``."""
    m = _SLICE.match(var)
    if not m:
        return [var]
    base, a, b = m.group(1), int(m.group(2)), int(m.group(3))
    if b < a:
        return None
    return [f"{base}[{i}]" for i in range(a, b + 1)]


_CONNECTION = {"from", "to", "gain", "offset"}


def _parse_connection(c: _Checker, item, path: tuple) -> list[ConnectionSpec]:
    gain, offset = 1.0, 0.0
    if isinstance(item, dict):
        item = c.mapping(item, path, "a connection", _CONNECTION)
        ends = []
        for key in ("from", "to"):
            end = item.get(key)
            if not isinstance(end, str) or not end.strip():
                c.error(path + ((key,) if key in item else ()),
                        f"connection: '{key}' must be 'component.variable', not {end!r}")
            ends.append(end)
        for key in ("gain", "offset"):
            if key in item:
                value = c.number(item[key], path + (key,), f"connection {key}")
                if value is None:
                    return []
                if key == "gain":
                    gain = value
                else:
                    offset = value
        if gain == 0.0:
            c.error(path + ("gain",), "connection gain 0 would cut the connection; remove it and set a value instead")
            return []
        if not all(isinstance(e, str) and e.strip() for e in ends):
            return []
        if "->" in ends[0] or "->" in ends[1]:
            c.error(path, "connection: 'from' and 'to' each name one 'component.variable'")
            return []
        text = f"{ends[0].strip()} -> {ends[1].strip()}"
        mapping = [f"gain {gain:g}"] * (gain != 1.0) + [f"offset {offset:g}"] * (offset != 0.0)
        label = text + (f" ({', '.join(mapping)})" if mapping else "")
    elif isinstance(item, str) and "->" in item:
        text = label = item.strip()
    else:
        c.error(path, f"a connection is written 'a.y -> b.u' or {{from: a.y, to: b.u, gain: g, offset: o}}, "
                      f"not {item!r}")
        return []
    left, _, right = text.partition("->")
    src, dst = parse_port(left), parse_port(right)
    if src is None or dst is None or "->" in right:
        c.error(path, f"malformed connection '{text}': write 'component.variable -> component.variable'")
        return []
    s_vars, d_vars = _expand(src[1]), _expand(dst[1])
    if s_vars is None or d_vars is None:
        c.error(path, f"connection '{text}': a slice [a:b] needs a <= b")
        return []
    if len(s_vars) != len(d_vars):
        c.error(path, f"connection '{text}': {len(s_vars)} source elements but {len(d_vars)} destination elements")
        return []
    line = c.line(path)
    return [ConnectionSpec(src[0], sv, dst[0], dv, label, line, gain, offset) for sv, dv in zip(s_vars, d_vars)]


_TOP = {"name", "description", "experiment", "components", "connections", "outputs", "events", "results",
        "supervisors"}
_EXPERIMENT = {"start", "stop", "step", "algorithm", "loop_tolerance", "loop_max_iterations", "init_max_iterations"}
_COMPONENT = {"fmu", "step", "parameters", "isolate", "timeout", "interface", "tolerance"}
_INTERFACES = ("co-simulation", "model-exchange")
_RESULTS = {"every", "mat", "report"}
_REPORT = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


def _parameter_value(c: _Checker, value, path: tuple, name: str):
    if isinstance(value, bool) or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            c.error(path, f"parameter '{name}' must be finite, not {value}")
            return None
        return value
    if isinstance(value, list) and value and all(
        isinstance(v, (int, float, bool)) and not isinstance(v, str) for v in value
    ):
        for i, v in enumerate(value):
            if isinstance(v, float) and not math.isfinite(v):
                c.error(path + (i,), f"parameter '{name}' element {i + 1} must be finite, not {v}")
                return None
        return list(value)
    c.error(path, f"parameter '{name}' must be a number, boolean, string or list of numbers, not {value!r}")
    return None


def parse_scenario(text: str, path: Path | None = None) -> Scenario:
    """Parse scenario text.

    Parameters
    ----------
    text : str
        YAML text.
    path : Path, optional
        File the text came from (for messages and relative paths).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With every problem found, each located by file and line.
    """
    file = str(path) if path else "<scenario>"
    data, lines, duplicates = compose_yaml(text, file)
    c = _Checker(file, lines)
    c.problems.extend(duplicates)
    if data is None:
        raise ScenarioError(Problem("the scenario is empty", file, 1))
    top = c.mapping(data, (), "the scenario", _TOP)
    if not isinstance(data, dict):
        raise ScenarioError(c.problems)

    name = top.get("name", path.stem if path else "scenario")
    if not isinstance(name, str):
        c.error(("name",), "name must be a string")
        name = "scenario"
    description = top.get("description", "")
    if not isinstance(description, str):
        c.error(("description",), "description must be a string")
        description = ""

    # experiment
    exp_raw = c.mapping(top.get("experiment"), ("experiment",), "experiment", _EXPERIMENT)
    if "experiment" not in top:
        c.error((), "missing 'experiment' (with start, stop and step)")
    start = c.number(exp_raw.get("start", 0.0), ("experiment", "start"), "experiment.start")
    stop = step = None
    for key in ("stop", "step"):
        if "experiment" in top and key not in exp_raw:
            c.error(("experiment",), f"experiment: missing '{key}'")
    if "stop" in exp_raw:
        stop = c.number(exp_raw["stop"], ("experiment", "stop"), "experiment.stop")
    if "step" in exp_raw:
        step = c.number(exp_raw["step"], ("experiment", "step"), "experiment.step", positive=True)
    algorithm = exp_raw.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        c.error(("experiment", "algorithm"), f"experiment.algorithm must be one of {', '.join(ALGORITHMS)}, not {algorithm!r}")
        algorithm = "gauss-seidel"
    tol = c.number(exp_raw.get("loop_tolerance", 1e-10), ("experiment", "loop_tolerance"), "experiment.loop_tolerance", positive=True)
    iters = {}
    for key, default in (("loop_max_iterations", 50), ("init_max_iterations", 100)):
        v = exp_raw.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            c.error(("experiment", key), f"experiment.{key} must be a positive integer, not {v!r}")
            v = default
        iters[key] = v
    if None not in (start, stop, step):
        if stop <= start:
            c.error(("experiment", "stop"), f"experiment.stop ({stop:g}) must be after start ({start:g})")
        elif to_ns(step) < 1:
            c.error(("experiment", "step"), f"experiment.step ({step:g} s) is below the 1 ns time resolution")
        elif (to_ns(stop) - to_ns(start)) % to_ns(step):
            c.error(("experiment", "stop"),
                    f"experiment.stop - start ({stop - start:g} s) is not a whole number of steps of {step:g} s")
    experiment = Experiment(start or 0.0, stop or 1.0, step or 1.0, algorithm, tol or 1e-10,
                            iters["loop_max_iterations"], iters["init_max_iterations"])

    # components
    comps_raw = c.mapping(top.get("components"), ("components",), "components")
    if not comps_raw:
        c.error(("components",) if "components" in top else (), "the scenario has no components")
    components: dict[str, ComponentSpec] = {}
    for cname, craw in comps_raw.items():
        cpath = ("components", cname)
        if not isinstance(cname, str) or not _NAME.match(cname):
            c.error(cpath, f"component name {cname!r} must be an identifier (letters, digits, _)")
            continue
        craw = c.mapping(craw, cpath, f"component '{cname}'", _COMPONENT)
        fmu = craw.get("fmu")
        if not isinstance(fmu, str) or not fmu.strip():
            c.error(cpath, f"component '{cname}': missing 'fmu' (path of the FMU file)")
            fmu = ""
        cstep = None
        if "step" in craw:
            cstep = c.number(craw["step"], cpath + ("step",), f"component '{cname}': step", positive=True)
            if cstep is not None and step is not None and to_ns(step) > 0:
                if to_ns(cstep) % to_ns(step):
                    c.error(cpath + ("step",),
                            f"component '{cname}': step {cstep:g} s is not an integer multiple of the base step {step:g} s")
        isolate = craw.get("isolate", False)
        if not isinstance(isolate, bool):
            c.error(cpath + ("isolate",), f"component '{cname}': isolate must be true or false, not {isolate!r}")
            isolate = False
        ctimeout = None
        if "timeout" in craw:
            ctimeout = c.number(craw["timeout"], cpath + ("timeout",), f"component '{cname}': timeout", positive=True)
            if ctimeout is not None and not isolate:
                c.error(cpath + ("timeout",), f"component '{cname}': timeout needs 'isolate: true' "
                                              f"(only an FMU in its own process can be stopped)")
        interface = craw.get("interface")
        if interface is not None and interface not in _INTERFACES:
            c.error(cpath + ("interface",),
                    f"component '{cname}': interface must be one of {', '.join(_INTERFACES)}, not {interface!r}")
            interface = None
        tolerance = None
        if "tolerance" in craw:
            tolerance = c.number(craw["tolerance"], cpath + ("tolerance",), f"component '{cname}': tolerance",
                                 positive=True)
            if tolerance is not None and tolerance >= 1.0:
                c.error(cpath + ("tolerance",), f"component '{cname}': tolerance {tolerance:g} is relative "
                                                f"and must be below 1")
                tolerance = None
        params_raw = c.mapping(craw.get("parameters"), cpath + ("parameters",), f"component '{cname}': parameters")
        params, plines = {}, {}
        for pname, pval in params_raw.items():
            ppath = cpath + ("parameters", pname)
            v = _parameter_value(c, pval, ppath, f"{cname}.{pname}")
            if v is not None:
                params[str(pname)] = v
                plines[str(pname)] = c.line(ppath)
        components[cname] = ComponentSpec(cname, fmu, cstep, params, c.line(cpath), c.line(cpath + ("fmu",)), plines,
                                          isolate=isolate, timeout=ctimeout, interface=interface,
                                          tolerance=tolerance)

    # connections
    conns_raw = top.get("connections") or []
    connections: list[ConnectionSpec] = []
    if not isinstance(conns_raw, list):
        c.error(("connections",), "connections must be a list of 'a.y -> b.u' strings or {from, to} mappings")
        conns_raw = []
    for i, item in enumerate(conns_raw):
        connections.extend(_parse_connection(c, item, ("connections", i)))

    # outputs and results
    outputs = None
    if "outputs" in top:
        raw = top["outputs"]
        if not isinstance(raw, list) or not all(isinstance(x, str) for x in raw):
            c.error(("outputs",), "outputs must be a list of 'component.variable' patterns")
        else:
            outputs = tuple((x, c.line(("outputs", i))) for i, x in enumerate(raw))
    res_raw = c.mapping(top.get("results"), ("results",), "results", _RESULTS)
    every = res_raw.get("every", 1)
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        c.error(("results", "every"), f"results.every must be a positive integer, not {every!r}")
        every = 1
    report = res_raw.get("report")
    if report is not None and (not isinstance(report, str) or not _REPORT.match(report)):
        c.error(("results", "report"), f"results.report must be 'package.module:function', not {report!r}")
        report = None
    mat = res_raw.get("mat", False)
    if not isinstance(mat, bool):
        c.error(("results", "mat"), "results.mat must be true or false")
        mat = False

    # events
    events: list[EventSpec] = []
    ev_raw = top.get("events") or []
    if not isinstance(ev_raw, list):
        c.error(("events",), "events must be a list of {time: T, set: {comp.var: value}}")
        ev_raw = []
    for i, ev in enumerate(ev_raw):
        epath = ("events", i)
        ev = c.mapping(ev, epath, "an event", {"time", "set"})
        if not ev:
            continue
        t = c.number(ev.get("time"), epath + ("time",), "event time") if "time" in ev else None
        if "time" not in ev:
            c.error(epath, "event: missing 'time'")
        sets_raw = c.mapping(ev.get("set"), epath + ("set",), "event 'set'")
        if not sets_raw:
            c.error(epath, "event: missing 'set' with at least one 'component.variable: value'")
        sets = []
        for key, val in sets_raw.items():
            port = parse_port(str(key))
            if port is None:
                c.error(epath + ("set", key), f"event: '{key}' is not 'component.variable'")
                continue
            v = _parameter_value(c, val, epath + ("set", key), str(key))
            if v is not None:
                sets.append((port[0], port[1], v))
        if t is not None and None not in (start, stop, step):
            if not (start <= t <= stop):
                c.error(epath + ("time",), f"event time {t:g} s is outside the experiment [{start:g}, {stop:g}] s")
            elif (to_ns(t) - to_ns(start)) % to_ns(step):
                c.error(epath + ("time",), f"event time {t:g} s is not on the base step grid ({step:g} s)")
        if t is not None:
            events.append(EventSpec(t, tuple(sets), c.line(epath)))

    # supervisors
    supervisors: list[SupervisorSpec] = []
    sup_raw = top.get("supervisors") or []
    if not isinstance(sup_raw, list):
        c.error(("supervisors",), "supervisors must be a list of {use: 'package.module:factory', with: {...}}")
        sup_raw = []
    for i, item in enumerate(sup_raw):
        spath = ("supervisors", i)
        item = c.mapping(item, spath, "a supervisor", {"use", "with"})
        use = item.get("use")
        if not isinstance(use, str) or not _REPORT.match(use):
            c.error(spath, f"supervisor: 'use' must be 'package.module:factory', not {use!r}")
            continue
        options = c.mapping(item.get("with"), spath + ("with",), f"supervisor '{use}': with")
        supervisors.append(SupervisorSpec(use, dict(options), c.line(spath)))

    if c.problems:
        raise ScenarioError(c.problems)
    return Scenario(
        name=name, path=path, experiment=experiment, components=components,
        connections=tuple(connections), events=tuple(sorted(events, key=lambda e: e.time)),
        results=ResultsSpec(outputs, every, mat, report, c.line(("results", "report"))), description=description,
        supervisors=tuple(supervisors),
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and parse a scenario file: YAML, or an SSP package (``.ssp``) or ``.ssd``.

    Raises
    ------
    ScenarioError
        If the file cannot be read or has problems (all listed).
    """
    path = Path(path).resolve()
    if path.suffix.lower() in (".ssp", ".ssd"):
        from .ssp import read_ssp

        return read_ssp(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(Problem("no such scenario file", str(path))) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(Problem(f"cannot read the scenario: {exc}", str(path))) from None
    return parse_scenario(text, path)
