"""Build small hand-written C test FMUs (FMI 2.0 / 3.0 Co-Simulation) with gcc.

Every model is one C file in ``src/`` plus a Python spec below; the spec is the
single source of the variables: it generates both ``modelDescription.xml`` and a
header ``model_vars.h`` (value references ``VR_<name>``, start values
``START_<name>``, the instantiation token), so the two cannot disagree.  Units
can be overridden per build; builds are cached by content hash.

All FMUs support get/set/free FMU state (and its serialization), accept any
communication step size, and report their direct feedthrough in
``<ModelStructure>``.  Value reference 0 is reserved for the FMI 3.0
independent variable ``time``; model variables start at 1, in the order listed.

Models (FMI versions; variables as ``name causality [default] unit``)
---------------------------------------------------------------------
Gain (2, 3)
    k parameter [1] 1, offset parameter [0] 1, u input [0] 1,
    y output 1: ``y = k*u + offset``, depends on u, correct right after u is set.
Lag (2, 3)
    a parameter [-1] 1/s, b parameter [1] 1/s, c parameter [1] 1,
    x0 parameter (fixed) [0] 1, u input [0] 1, x output 1, y output 1:
    ``x' = a*x + b*u``, ``y = c*x``, no feedthrough.  doStep is exact for u held
    over the step: ``x+ = e^(a h) x + (e^(a h) - 1)/a * b u`` (``x + h b u`` at a = 0).
Counter (2)
    u input [0] 1, n output 1 (completed doStep calls), t_end output s (t + h of
    the last step), u_held output 1 (u at the start of the last step).  All
    outputs are 0 before the first step and change only in doStep.
Faulty (2)
    fail_time parameter [1e9] s, mode parameter Integer [0], u input [0] 1,
    y output s (time reached by the last step; the start time before the first).
    A step fails when it would end after fail_time: mode 0 doStep returns Error
    and logs "Faulty: forced failure at t=<t>"; mode 1 y becomes NaN; mode 2 doStep
    returns Discard (lastSuccessfulTime = t); mode 3 fmi2SetReal(u) returns Error
    once the current time has reached fail_time.
Adder2 (2)
    k1 parameter [1] 1, k2 parameter [1] 1, u1 input [0] 1, u2 input [0] 1,
    y output 1: ``y = k1*u1 + k2*u2``, depends on u1 and u2.

Table-driven models (:data:`TABLE_MODELS`, C glue ``src/table_*.h``): the spec also
generates the C struct of the variables and a table the glue reads and writes them
through, so they may use every FMI 3.0 scalar type, arrays, continuous states and
event indicators, and offer Model Exchange.  They are kept apart from
:data:`MODELS`, whose tests assume Co-Simulation and the scalar glue.

BouncingBall (2, 3; ME)
    g [9.81] m/s2, e [0.7] 1, v_min [0.1] m/s parameters; states h [1] m and v [0]
    m/s (outputs), bounces and resting outputs.  ``h' = v``, ``v' = -g``; the event
    indicator is h: at impact ``v := -e v``, and the ball rests once the rebound is
    slower than v_min.
Stair (2, 3; ME, needs completedIntegratorStep)
    period [0.25] s, threshold [1e9] 1, stop_count [0] parameters; count output
    (time events: +1 at every multiple of period after the start), state x with
    ``x' = count`` (output), latched output (set by a step event at the first
    completed integrator step with x > threshold); the model asks to terminate when
    count reaches stop_count > 0.
LagME (2, 3; ME)
    ``x' = a x + b u`` (state x, output, start settable), ``y = c x`` (no
    feedthrough), ``yd = a x + b u`` (depends on u).
Types3 (3; CS)
    one input ``<T>_in`` and output ``<T>_out = <T>_in`` per FMI 3.0 scalar type T;
    arrays: ``y = gains .* u`` (Float64[3]), ``count_sum = sum(counts)`` (Int32[2]
    parameter, Int64 output); steps output; event_every parameter (every n-th doStep
    reports eventHandlingNeeded, an event it handled itself); terminate_at parameter
    (doStep asks to terminate once it reaches it).
SecondOrder (2)
    wn parameter [10] rad/s, zeta parameter [0.2] 1, k parameter [1] 1, eps parameter
    [0] 1, x0, v0 parameters (fixed) [0], u input [0] 1, x output 1, v output 1/s:
    ``x'' = wn^2 (k u - x - eps x^3) - 2 zeta wn x'``, ``v = x'``, no feedthrough;
    doStep holds u and integrates with RK4 substeps of at most 0.02/wn.
LeadLag (2)
    a parameter [-1] 1/s, b parameter [1] 1/s, c parameter [1] 1, d parameter [0] 1,
    x0 parameter (fixed) [0] 1, u input [0] 1, y output 1: ``x' = a*x + b*u``,
    ``y = c*x + d*u`` (depends on u; a PI controller with a = 0), exact zero-order hold.

Hostile models (:data:`HOSTILE_MODELS`; kept out of :data:`MODELS` so that tests
running every model in the test process never load them)
--------------------------------------------------------------------------------
Doomed (2, 3)
    fail_time parameter [1e9] s, delay parameter [0.1] s, mode parameter Integer
    [0], u input [0] 1, y output s (time reached by the last step).  Once a step
    would end after fail_time, doStep: mode 0 segfaults, 1 aborts, 2 never
    returns, 3 calls exit(3), 4 sleeps delay seconds and completes.

Examples
--------
>>> from tests.cfmus.build import build_fmu
>>> path = build_fmu("Gain", units={"u": "mm", "y": "kN"}, name="Spring")
"""

from __future__ import annotations

import hashlib
import math
import os
import random
import re
import shutil
import subprocess
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path

__all__ = ["MODELS", "HOSTILE_MODELS", "TABLE_MODELS", "UNITS", "FmuBuildError", "ModelSpec", "Unit", "Variable", "bad_fmus", "build_fmu"]

SOURCE_DIR = Path(__file__).resolve().parent / "src"
# The FMI glue shared by the project's compiled FMUs (fmi_glue_core.h, fmi<v>_glue_common.h, ...).
GLUE_DIR = Path(__file__).resolve().parents[2] / "components" / "common" / "fmi_c"
DEFAULT_CACHE_DIR = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "cosim-test-fmus"
PLATFORM_DIR = {2: "linux64", 3: "x86_64-linux"}
COMPILE_FLAGS = ("-O2", "-fPIC", "-shared", "-std=gnu11", "-fvisibility=hidden", "-Wall", "-Wextra")
LOG_CATEGORIES = ("logStatusWarning", "logStatusDiscard", "logStatusError")
# Fixed zip timestamps make equal builds byte-identical.
ZIP_DATE_TIME = (2020, 1, 1, 0, 0, 0)


class FmuBuildError(RuntimeError):
    """Raised when a test FMU cannot be compiled or packaged."""


@dataclass(frozen=True)
class Unit:
    """A unit as SI base-unit exponents with ``value_SI = factor * value + offset``."""

    kg: int = 0
    m: int = 0
    s: int = 0
    A: int = 0
    K: int = 0
    mol: int = 0
    cd: int = 0
    rad: int = 0
    factor: float = 1.0
    offset: float = 0.0

    def base_unit_attributes(self) -> dict[str, str]:
        """Attributes of the ``<BaseUnit>`` element (defaults left out)."""
        attributes = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value != f.default:
                attributes[f.name] = repr(float(value)) if isinstance(value, float) else str(value)
        return attributes


UNITS: dict[str, Unit] = {
    "1": Unit(),
    "m": Unit(m=1),
    "mm": Unit(m=1, factor=1e-3),
    "km": Unit(m=1, factor=1e3),
    "s": Unit(s=1),
    "ms": Unit(s=1, factor=1e-3),
    "1/s": Unit(s=-1),
    "Hz": Unit(s=-1),
    "m/s": Unit(m=1, s=-1),
    "m/s2": Unit(m=1, s=-2),
    "rad/s": Unit(rad=1, s=-1),
    "kg": Unit(kg=1),
    "N": Unit(kg=1, m=1, s=-2),
    "kN": Unit(kg=1, m=1, s=-2, factor=1e3),
    "N.m": Unit(kg=1, m=2, s=-2),
    "Pa": Unit(kg=1, m=-1, s=-2),
    "kPa": Unit(kg=1, m=-1, s=-2, factor=1e3),
    "K": Unit(K=1),
    "degC": Unit(K=1, offset=273.15),
    "rad": Unit(rad=1),
    "deg": Unit(rad=1, factor=math.pi / 180.0),
    "A": Unit(A=1),
    "V": Unit(kg=1, m=2, s=-3, A=-1),
}


@dataclass(frozen=True)
class Variable:
    """One scalar variable of a test model.

    ``depends_on`` lists the inputs an output depends on instantaneously (direct
    feedthrough); ``initial_depends_on`` the knowns (inputs, parameters) a
    calculated output depends on during initialization, ``None`` meaning "all".
    """

    name: str
    causality: str  # parameter | input | output
    variability: str  # fixed | tunable | continuous | discrete
    description: str
    start: float | int | None = 0.0
    unit: str | None = "1"
    type: str = "Real"  # Real | Integer
    initial: str | None = None  # outputs only: exact | calculated
    depends_on: tuple[str, ...] = ()
    initial_depends_on: tuple[str, ...] | None = ()


@dataclass(frozen=True)
class ModelSpec:
    """A test model: its C source ``src/<name>.c`` and its variables in VR order."""

    name: str
    description: str
    variables: tuple[Variable, ...]
    fmi_versions: tuple[int, ...] = (2,)
    value_references: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "value_references", {v.name: i + 1 for i, v in enumerate(self.variables)})


def _parameter(name: str, start: float | int, description: str, unit: str | None = "1",
               variability: str = "tunable", type: str = "Real") -> Variable:
    return Variable(name, "parameter", variability, description, start, unit, type)


def _input(name: str, description: str, unit: str = "1") -> Variable:
    return Variable(name, "input", "continuous", description, 0.0, unit)


def _calculated_output(name: str, description: str, depends_on: tuple[str, ...],
                       initial_depends_on: tuple[str, ...] | None, unit: str = "1") -> Variable:
    return Variable(name, "output", "continuous", description, None, unit, initial="calculated",
                    depends_on=depends_on, initial_depends_on=initial_depends_on)


def _step_output(name: str, description: str, unit: str = "1") -> Variable:
    return Variable(name, "output", "discrete", description, 0.0, unit, initial="exact")


MODELS: dict[str, ModelSpec] = {
    spec.name: spec
    for spec in (
        ModelSpec("Gain", "Static gain y = k*u + offset", (
            _parameter("k", 1.0, "Gain factor"),
            _parameter("offset", 0.0, "Output offset"),
            _input("u", "Input"),
            _calculated_output("y", "Output k*u + offset", ("u",), ("k", "offset", "u")),
        ), fmi_versions=(2, 3)),
        ModelSpec("Lag", "First-order linear system x' = a*x + b*u, y = c*x, exact zero-order hold", (
            _parameter("a", -1.0, "State coefficient", "1/s"),
            _parameter("b", 1.0, "Input coefficient", "1/s"),
            _parameter("c", 1.0, "Output coefficient"),
            _parameter("x0", 0.0, "Initial state", variability="fixed"),
            _input("u", "Input, held constant over each step"),
            _calculated_output("x", "State", (), ("x0",)),
            _calculated_output("y", "Output c*x", (), ("c", "x0")),
        ), fmi_versions=(2, 3)),
        ModelSpec("Counter", "Records the master's doStep calls and the input it was given", (
            _input("u", "Input, sampled at the start of each step"),
            _step_output("n", "Number of completed doStep calls"),
            _step_output("t_end", "End time t + h of the last step", "s"),
            _step_output("u_held", "Value of u at the start of the last step"),
        )),
        ModelSpec("Faulty", "Fails on purpose once a step would end after fail_time", (
            _parameter("fail_time", 1e9, "Time after which the failure is triggered", "s", "fixed"),
            _parameter("mode", 0, "0 error, 1 NaN output, 2 discard, 3 error on setting u", None,
                       "fixed", "Integer"),
            _input("u", "Input (setting it fails in mode 3)"),
            _calculated_output("y", "Time reached by the last step", (), None, "s"),
        )),
        ModelSpec("Adder2", "Weighted sum y = k1*u1 + k2*u2", (
            _parameter("k1", 1.0, "Weight of u1"),
            _parameter("k2", 1.0, "Weight of u2"),
            _input("u1", "First input"),
            _input("u2", "Second input"),
            _calculated_output("y", "Output k1*u1 + k2*u2", ("u1", "u2"), ("k1", "k2", "u1", "u2")),
        )),
        ModelSpec("SecondOrder", "Damped oscillator x'' = wn^2 (k u - x - eps x^3) - 2 zeta wn x'", (
            _parameter("wn", 10.0, "Natural frequency", "rad/s"),
            _parameter("zeta", 0.2, "Damping ratio"),
            _parameter("k", 1.0, "Static gain"),
            _parameter("eps", 0.0, "Cubic stiffness coefficient"),
            _parameter("x0", 0.0, "Initial position", variability="fixed"),
            _parameter("v0", 0.0, "Initial velocity", "1/s", "fixed"),
            _input("u", "Input, held constant over each step"),
            _calculated_output("x", "Position", (), ("x0",)),
            _calculated_output("v", "Velocity", (), ("v0",), "1/s"),
        )),
        ModelSpec("LeadLag", "First-order system with feedthrough x' = a*x + b*u, y = c*x + d*u", (
            _parameter("a", -1.0, "State coefficient", "1/s"),
            _parameter("b", 1.0, "Input coefficient", "1/s"),
            _parameter("c", 1.0, "Output coefficient"),
            _parameter("d", 0.0, "Feedthrough coefficient"),
            _parameter("x0", 0.0, "Initial state", variability="fixed"),
            _input("u", "Input, held constant over each step"),
            _calculated_output("y", "Output c*x + d*u", ("u",), ("c", "d", "x0", "u")),
        )),
    )
}


HOSTILE_MODELS: dict[str, ModelSpec] = {
    spec.name: spec
    for spec in (
        ModelSpec("Doomed", "Crashes, aborts, hangs, exits or slows down once a step would end after fail_time", (
            _parameter("fail_time", 1e9, "Time after which the failure is triggered", "s", "fixed"),
            _parameter("delay", 0.1, "Sleep per step in mode 4", "s", "fixed"),
            _parameter("mode", 0, "0 segfault, 1 abort, 2 hang, 3 exit(3), 4 slow steps", None,
                       "fixed", "Integer"),
            _input("u", "Input (unused)"),
            _calculated_output("y", "Time reached by the last step", (), None, "s"),
        ), fmi_versions=(2, 3)),
    )
}


def build_fmu(model: str, fmi_version: int = 2, out_dir: Path | None = None,
              units: dict[str, str] | None = None, name: str | None = None) -> Path:
    """Compile a test model into an FMU, or return the cached one.

    Parameters
    ----------
    model : str
        Name of a model in :data:`MODELS` (``Gain``, ``Lag``, ``Counter``,
        ``Faulty``, ``Adder2``, ``SecondOrder``, ``LeadLag``), :data:`HOSTILE_MODELS` (``Doomed``)
        or :data:`TABLE_MODELS` (``BouncingBall``, ``Stair``, ``LagME``, ``Types3``).
    fmi_version : int
        2 or 3 (FMI 3.0 only where the model lists it).
    out_dir : Path, optional
        Cache directory; defaults to ``$XDG_CACHE_HOME/cosim-test-fmus``.
    units : dict of str to str, optional
        Unit overrides by variable name, each a key of :data:`UNITS`.
    name : str, optional
        Model identifier (a C identifier); defaults to ``<model>_fmi<version>``
        plus a hash of ``units`` when units are overridden, so that every
        distinct build has its own identifier.

    Returns
    -------
    Path
        ``<out_dir>/<identifier>-<hash>/<identifier>.fmu``.

    Raises
    ------
    ValueError
        Unknown model, FMI version, variable or unit, or an invalid name.
    FmuBuildError
        gcc is missing or the compilation failed.
    """
    if model in TABLE_MODELS:
        return _build_table_fmu(model, fmi_version, out_dir, units, name)
    spec = _model_spec(model, fmi_version)
    units = dict(units or {})
    variable_units = _variable_units(spec, units)
    if name is None:
        name = f"{model}_fmi{fmi_version}"
        if units:
            name += "_" + _digest(repr(sorted(units.items())))[:8]
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise ValueError(f"FMU name {name!r} is not a C identifier")

    sources = [SOURCE_DIR / f for f in ("model_api.h", "model_glue.h", f"fmi{fmi_version}_common.h", f"{model}.c")]
    key = _digest(Path(__file__).read_bytes(), *(p.read_bytes() for p in [*sources, *_glue_headers()]),
                  repr((fmi_version, name, sorted(units.items()))).encode())
    out_dir = Path(out_dir) if out_dir is not None else DEFAULT_CACHE_DIR
    fmu_path = out_dir / f"{name}-{key[:16]}" / f"{name}.fmu"
    if fmu_path.is_file():
        return fmu_path

    token = "{" + str(uuid.UUID(key[:32])) + "}"
    description = _model_description(spec, fmi_version, name, token, variable_units)
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=fmu_path.parent) as work:
        work_dir = Path(work)
        (work_dir / "model_vars.h").write_text(_model_header(spec, token))
        library = work_dir / f"{name}.so"
        _compile(SOURCE_DIR / f"{model}.c", library, fmi_version, work_dir)
        partial = work_dir / f"{name}.fmu"
        _write_zip(partial, {
            "modelDescription.xml": description.encode(),
            f"binaries/{PLATFORM_DIR[fmi_version]}/{name}.so": library.read_bytes(),
            f"sources/{model}.c": (SOURCE_DIR / f"{model}.c").read_bytes(),
        })
        os.replace(partial, fmu_path)  # atomic: concurrent builders never see half a file
    return fmu_path


def bad_fmus(out_dir: Path) -> dict[str, Path]:
    """Write broken or hostile FMU files for error tests.

    Parameters
    ----------
    out_dir : Path
        Directory to write ``<kind>.fmu`` files into.

    Returns
    -------
    dict of str to Path
        ``not_a_zip`` (random bytes), ``no_model_description`` (zip without
        ``modelDescription.xml``), ``no_linux_binary`` (valid description, only
        ``binaries/win64/<id>.dll``), ``zip_slip`` (valid Gain FMU plus an entry
        ``../../evil.txt``), ``bad_xml`` (``modelDescription.xml`` not
        well-formed), ``truncated`` (a valid FMU cut in half).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    valid = build_fmu("Gain")
    with zipfile.ZipFile(valid) as zf:
        entries = {info.filename: zf.read(info) for info in zf.infolist()}
    description = entries["modelDescription.xml"]
    binary = next(name for name in entries if name.startswith("binaries/"))
    identifier = Path(binary).stem
    paths = {kind: out_dir / f"{kind}.fmu" for kind in
             ("not_a_zip", "no_model_description", "no_linux_binary", "zip_slip", "bad_xml", "truncated")}

    noise = bytearray(random.Random(0).randbytes(4096))
    noise[:2] = b"\x00\x00"  # never the zip magic "PK"
    paths["not_a_zip"].write_bytes(bytes(noise))
    _write_zip(paths["no_model_description"], {k: v for k, v in entries.items() if k != "modelDescription.xml"})
    _write_zip(paths["no_linux_binary"], {"modelDescription.xml": description,
                                          f"binaries/win64/{identifier}.dll": b"MZ not a real library"})
    shutil.copyfile(valid, paths["zip_slip"])
    with zipfile.ZipFile(paths["zip_slip"], "a") as zf:
        zf.writestr(zipfile.ZipInfo("../../evil.txt", ZIP_DATE_TIME), b"written outside the extraction folder\n")
    _write_zip(paths["bad_xml"], {**entries, "modelDescription.xml": description[: len(description) // 2]})
    data = valid.read_bytes()
    paths["truncated"].write_bytes(data[: len(data) // 2])
    return paths


def _model_spec(model: str, fmi_version: int) -> ModelSpec:
    known = {**MODELS, **HOSTILE_MODELS}
    if model not in known:
        raise ValueError(f"unknown test model {model!r}; known: {', '.join(known)}")
    spec = known[model]
    if fmi_version not in spec.fmi_versions:
        raise ValueError(f"model {model!r} is built for FMI {spec.fmi_versions}, not {fmi_version!r}")
    return spec


def _variable_units(spec: ModelSpec, units: dict[str, str]) -> dict[str, str | None]:
    """Units by variable name after the overrides; every problem reported at once."""
    problems = []
    reals = {v.name for v in spec.variables if v.type == "Real"}
    for variable, unit in units.items():
        if variable not in reals:
            problems.append(f"{spec.name} has no Real variable {variable!r} (has {', '.join(sorted(reals))})")
        if unit not in UNITS:
            problems.append(f"unit {unit!r} of {variable!r} is not one of {', '.join(UNITS)}")
    if problems:
        raise ValueError("; ".join(problems))
    return {v.name: units.get(v.name, v.unit) for v in spec.variables}


def _digest(*parts: bytes | str) -> str:
    h = hashlib.sha256()
    for part in parts:
        data = part.encode() if isinstance(part, str) else part
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def _c_number(value: float | int) -> str:
    return str(value) if isinstance(value, int) else repr(float(value))


def _model_header(spec: ModelSpec, token: str) -> str:
    lines = ["/* Generated by tests/cfmus/build.py from the model spec. */",
             f'#define MODEL_TOKEN "{token}"']
    for v in spec.variables:
        lines.append(f"#define VR_{v.name} {spec.value_references[v.name]}u")
        if v.start is not None:
            lines.append(f"#define START_{v.name} {_c_number(v.start)}")
    return "\n".join(lines) + "\n"


def _model_description(spec: ModelSpec, fmi_version: int, identifier: str, token: str,
                       variable_units: dict[str, str | None]) -> str:
    fmi3 = fmi_version == 3
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0" if fmi3 else "2.0",
        "modelName": spec.name,
        ("instantiationToken" if fmi3 else "guid"): token,
        "description": spec.description,
        "generationTool": "cosim tests/cfmus/build.py",
        "variableNamingConvention": "structured",
        **({} if fmi3 else {"numberOfEventIndicators": "0"}),
    })
    capabilities = {"modelIdentifier": identifier, "canHandleVariableCommunicationStepSize": "true"}
    if fmi3:
        capabilities.update(canGetAndSetFMUState="true", canSerializeFMUState="true", hasEventMode="false",
                            providesIntermediateUpdate="false")
    else:
        capabilities.update(canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                            canNotUseMemoryManagementFunctions="true")
    ET.SubElement(root, "CoSimulation", capabilities)

    used_units = {u for u in variable_units.values() if u is not None} | ({"s"} if fmi3 else set())
    unit_definitions = ET.SubElement(root, "UnitDefinitions")
    for unit_name in sorted(used_units):
        unit = ET.SubElement(unit_definitions, "Unit", {"name": unit_name})
        ET.SubElement(unit, "BaseUnit", UNITS[unit_name].base_unit_attributes())
    log_categories = ET.SubElement(root, "LogCategories")
    for category in LOG_CATEGORIES:
        ET.SubElement(log_categories, "Category", {"name": category})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stopTime": "1", "stepSize": "0.01"})

    variables = ET.SubElement(root, "ModelVariables")
    if fmi3:
        ET.SubElement(variables, "Float64", {"name": "time", "valueReference": "0", "causality": "independent",
                                             "variability": "continuous", "description": "Simulation time",
                                             "unit": "s"})
    for v in spec.variables:
        attributes = {"name": v.name, "valueReference": str(spec.value_references[v.name]),
                      "description": v.description, "causality": v.causality, "variability": v.variability}
        if v.initial is not None:
            attributes["initial"] = v.initial
        type_attributes = {}
        if v.start is not None:
            type_attributes["start"] = _c_number(v.start)
        if variable_units[v.name] is not None:
            type_attributes["unit"] = variable_units[v.name]
        if fmi3:
            ET.SubElement(variables, "Float64" if v.type == "Real" else "Int32", {**attributes, **type_attributes})
        else:
            scalar = ET.SubElement(variables, "ScalarVariable", attributes)
            ET.SubElement(scalar, v.type, type_attributes)

    # FMI 2.0 refers to variables by 1-based index in ModelVariables, FMI 3.0 by value reference;
    # both coincide with spec.value_references here (FMI 3.0 adds `time` at value reference 0).
    def unknown(tag: str, v: Variable, depends_on: tuple[str, ...] | None) -> None:
        key = "valueReference" if fmi3 else "index"
        attributes = {key: str(spec.value_references[v.name])}
        if depends_on is not None:
            attributes["dependencies"] = " ".join(str(spec.value_references[d]) for d in depends_on)
        ET.SubElement(structure if fmi3 else groups[tag], tag if fmi3 else "Unknown", attributes)

    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in spec.variables if v.causality == "output"]
    initial_unknowns = [v for v in outputs if v.initial == "calculated"]
    groups = {}
    if not fmi3:
        groups["Output"] = ET.SubElement(structure, "Outputs")
        if initial_unknowns:
            groups["InitialUnknown"] = ET.SubElement(structure, "InitialUnknowns")
    for v in outputs:
        unknown("Output", v, v.depends_on)
    for v in initial_unknowns:
        unknown("InitialUnknown", v, v.initial_depends_on)

    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _fmi_header_dir(fmi_version: int) -> Path:
    """Folder of ``fmi<version>Functions.h`` inside the installed fmpy."""
    import fmpy

    code_dir = Path(fmpy.__file__).resolve().parent / "c-code"
    header = f"fmi{fmi_version}Functions.h"
    for candidate in (code_dir, code_dir / f"fmi{fmi_version}", *code_dir.rglob("*")):
        if (candidate / header).is_file():
            return candidate
    raise FmuBuildError(f"{header} not found under {code_dir}")


def _glue_headers() -> list[Path]:
    """The shared FMI glue headers, sorted (they are part of every build's cache key)."""
    return sorted(GLUE_DIR.glob("*.h"))


def _compile(source: Path, library: Path, fmi_version: int, generated_dir: Path) -> None:
    compiler = shutil.which("gcc")
    if compiler is None:
        raise FmuBuildError("gcc is needed to build the C test FMUs and was not found on PATH")
    command = [compiler, *COMPILE_FLAGS, f"-DFMI_VERSION={fmi_version}", f"-I{generated_dir}", f"-I{SOURCE_DIR}",
               f"-I{GLUE_DIR}", f"-I{_fmi_header_dir(fmi_version)}", "-o", str(library), str(source), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise FmuBuildError(f"compiling {source.name} failed:\n{' '.join(command)}\n{result.stderr}")


def _write_zip(path: Path, entries: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in entries.items():
            info = zipfile.ZipInfo(name, ZIP_DATE_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.endswith(".so") else 0o644) << 16
            zf.writestr(info, data)


# --- table-driven models ----------------------------------------------------------------

# FMI 3.0 type -> (C type, FMI 2.0 element or None, C literal suffix)
_TABLE_TYPES: dict[str, tuple[str, str | None]] = {
    "Float32": ("float", None), "Float64": ("double", "Real"),
    "Int8": ("int8_t", None), "UInt8": ("uint8_t", None), "Int16": ("int16_t", None),
    "UInt16": ("uint16_t", None), "Int32": ("int32_t", "Integer"), "UInt32": ("uint32_t", None),
    "Int64": ("int64_t", None), "UInt64": ("uint64_t", None), "Boolean": ("bool", "Boolean"),
}
_TABLE_CAUSALITY = {"parameter": "CAUS_PARAMETER", "input": "CAUS_INPUT", "output": "CAUS_OUTPUT",
                    "local": "CAUS_LOCAL"}


@dataclass(frozen=True)
class TableVariable:
    """One variable of a table-driven model (scalar or, in FMI 3.0, array).

    ``derivative_of`` makes the variable the derivative of a continuous state;
    ``event_indicator`` lists it as an event indicator; ``depends_on`` names the
    inputs an output depends on instantaneously.
    """

    name: str
    causality: str  # parameter | input | output | local
    variability: str  # fixed | tunable | discrete | continuous
    description: str
    type: str = "Float64"  # an FMI 3.0 type name
    start: float | int | bool | tuple | None = 0.0
    unit: str | None = None
    initial: str | None = None
    dims: tuple[int, ...] = ()
    depends_on: tuple[str, ...] = ()
    derivative_of: str | None = None
    event_indicator: bool = False

    @property
    def field(self) -> str:
        """The C struct field: the name with non-identifier characters replaced."""
        return re.sub(r"\W", "_", self.name).rstrip("_")

    @property
    def count(self) -> int:
        return math.prod(self.dims) if self.dims else 1


@dataclass(frozen=True)
class TableModel:
    """A table-driven test model: ``src/<name>.c`` and its variables in value-reference order."""

    name: str
    description: str
    variables: tuple[TableVariable, ...]
    fmi_versions: tuple[int, ...] = (2, 3)
    interfaces: tuple[str, ...] = ("ModelExchange",)
    needs_completed_integrator_step: bool = False
    value_references: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "value_references", {v.name: i + 1 for i, v in enumerate(self.variables)})

    @property
    def derivatives(self) -> list[TableVariable]:
        return [v for v in self.variables if v.derivative_of]

    @property
    def indicators(self) -> list[TableVariable]:
        return [v for v in self.variables if v.event_indicator]


def _tv(name, causality, variability, description, type="Float64", start=0.0, unit=None, **kw) -> TableVariable:
    return TableVariable(name, causality, variability, description, type, start, unit, **kw)


def _calc(name, description, causality="output", type="Float64", unit=None, **kw) -> TableVariable:
    variability = "continuous" if type in ("Float32", "Float64") else "discrete"
    return TableVariable(name, causality, variability, description, type, None, unit, initial="calculated", **kw)


_SCALAR_TYPES = ("Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
                 "Boolean")

TABLE_MODELS: dict[str, TableModel] = {
    spec.name: spec
    for spec in (
        TableModel("BouncingBall", "Bouncing ball: state events at impact", (
            _tv("g", "parameter", "fixed", "Gravity", start=9.81, unit="m/s2"),
            _tv("e", "parameter", "tunable", "Coefficient of restitution", start=0.7, unit="1"),
            _tv("v_min", "parameter", "fixed", "Rebound speed below which the ball rests", start=0.1, unit="m/s"),
            _tv("h", "output", "continuous", "Height above the floor", start=1.0, unit="m", initial="exact"),
            _calc("der(h)", "Vertical speed", "local", unit="m/s", derivative_of="h"),
            _tv("v", "output", "continuous", "Vertical speed, up positive", start=0.0, unit="m/s", initial="exact"),
            _calc("der(v)", "Vertical acceleration", "local", unit="m/s2", derivative_of="v"),
            _calc("z", "Event indicator: the height while the ball flies", "local", unit="m", event_indicator=True),
            _tv("bounces", "output", "discrete", "Number of impacts", type="Int32", start=0, initial="exact"),
            _tv("resting", "output", "discrete", "The ball lies on the floor", type="Boolean", start=False,
                initial="exact"),
        )),
        TableModel("Stair", "Counter with time events, its integral, and a step event", (
            _tv("period", "parameter", "fixed", "Time between two counts", start=0.25, unit="s"),
            _tv("threshold", "parameter", "tunable", "Level of x that latches", start=1e9, unit="s"),
            _tv("stop_count", "parameter", "fixed", "Count that ends the simulation (0: never)", type="Int32",
                start=0),
            _tv("count", "output", "discrete", "Number of periods elapsed", type="Int32", start=0,
                initial="exact"),
            _tv("x", "output", "continuous", "Integral of count", start=0.0, unit="s", initial="exact"),
            _calc("der(x)", "count as a rate", "local", unit="1", derivative_of="x"),
            _tv("latched", "output", "discrete", "x exceeded threshold at a completed integrator step",
                type="Boolean", start=False, initial="exact"),
        ), needs_completed_integrator_step=True),
        TableModel("LagME", "First-order linear system x' = a*x + b*u, y = c*x", (
            _tv("a", "parameter", "tunable", "State coefficient", start=-1.0, unit="1/s"),
            _tv("b", "parameter", "tunable", "Input coefficient", start=1.0, unit="1/s"),
            _tv("c", "parameter", "tunable", "Output coefficient", start=1.0, unit="1"),
            _tv("u", "input", "continuous", "Input", start=0.0, unit="1"),
            _tv("x", "output", "continuous", "State", start=0.0, unit="1", initial="exact"),
            _calc("der(x)", "State derivative", "local", unit="1/s", derivative_of="x"),
            _calc("y", "Output c*x", unit="1"),
            _calc("yd", "Output a*x + b*u", unit="1/s", depends_on=("u",)),
        )),
        TableModel("Types3", "Every FMI 3.0 scalar type passed through, arrays, and the doStep flags", (
            *(_tv(f"{t}_in", "input", "continuous" if t.startswith("Float") else "discrete", f"{t} input",
                  type=t, start=False if t == "Boolean" else 0) for t in _SCALAR_TYPES),
            *(_calc(f"{t}_out", f"{t}_in passed through", type=t, depends_on=(f"{t}_in",)) for t in _SCALAR_TYPES),
            _tv("gains", "parameter", "tunable", "Element-wise gains", start=(1.0, 2.0, 3.0), dims=(3,)),
            _tv("u", "input", "continuous", "Array input", start=(0.0, 0.0, 0.0), dims=(3,)),
            _calc("y", "gains .* u", dims=(3,), depends_on=("u",)),
            _tv("counts", "parameter", "tunable", "Integers to add", type="Int32", start=(1, 2), dims=(2,)),
            _calc("count_sum", "Sum of counts", type="Int64"),
            _tv("steps", "output", "discrete", "Number of doStep calls", type="Int32", start=0, initial="exact"),
            _tv("event_every", "parameter", "tunable", "Every n-th doStep reports an event it handled (0: none)",
                type="Int32", start=0),
            _tv("terminate_at", "parameter", "tunable", "Time at which doStep asks to terminate", start=1e9,
                unit="s"),
        ), fmi_versions=(3,), interfaces=("CoSimulation",)),
    )
}


def _table_c_literal(v: TableVariable, value) -> str:
    if v.type == "Boolean":
        return "1" if value else "0"
    if v.type == "Float32":
        return repr(float(value)) + "f"
    if v.type == "Float64":
        return repr(float(value))
    suffix = {"UInt64": "ull", "Int64": "ll", "UInt32": "u"}.get(v.type, "")
    return f"{int(value)}{suffix}"


def _table_headers(spec: TableModel, fmi_version: int, token: str) -> tuple[str, str]:
    """``model_data.h`` (struct, counts) and ``model_table.h`` (VARS, start values, states)."""
    c_type = {t: ("int" if fmi_version == 2 and t == "Boolean" else c) for t, (c, _) in _TABLE_TYPES.items()}
    states = [spec.variables[[v.name for v in spec.variables].index(d.derivative_of)] for d in spec.derivatives]
    data = ["/* Generated by tests/cfmus/build.py from the model spec. */",
            f'#define MODEL_TOKEN "{token}"',
            f"#define N_STATES {len(states)}",
            f"#define N_EVENT_INDICATORS {len(spec.indicators)}",
            f"#define HAS_ME {int('ModelExchange' in spec.interfaces)}",
            f"#define HAS_CS {int('CoSimulation' in spec.interfaces)}",
            "#include <stdint.h>", "#include <stdbool.h>", "typedef struct {"]
    for v in spec.variables:
        dims = "".join(f"[{d}]" for d in v.dims)
        data.append(f"    {c_type[v.type]} {v.field}{dims}; /* {v.description} */")
    data.append("} ModelData;")

    table = ["/* Generated by tests/cfmus/build.py from the model spec. */",
             "#include <stddef.h>", "static const VarInfo VARS[] = {"]
    for v in spec.variables:
        element = f"((ModelData *)0)->{v.field}" + "[0]" * len(v.dims)
        table.append(f"    {{{spec.value_references[v.name]}u, T_{v.type.upper()}, offsetof(ModelData, {v.field}), "
                     f"sizeof({element}), {v.count}u, {_TABLE_CAUSALITY[v.causality]}, "
                     f"{int(v.variability == 'fixed')}}},")
    table.append("};")
    table.append("static void table_reset(ModelData *d) {")
    for v in spec.variables:
        if v.start is None:
            continue
        values = v.start if isinstance(v.start, tuple) else (v.start,)
        target = f"(({c_type[v.type]} *)d->{v.field})" if v.dims else None
        for i, value in enumerate(values):
            lhs = f"{target}[{i}]" if target else f"d->{v.field}"
            table.append(f"    {lhs} = {_table_c_literal(v, value)};")
    table.append("}")

    def copy(function: str, const: str, lines: list[str]) -> None:
        table.append(f"static void {function}({const}ModelData *d, {'' if const else 'const '}double a[]) {{")
        table.extend(lines or ["    (void)d; (void)a;"])
        table.append("}")

    copy("table_get_states", "const ", [f"    a[{i}] = d->{s.field};" for i, s in enumerate(states)])
    copy("table_set_states", "", [f"    d->{s.field} = a[{i}];" for i, s in enumerate(states)])
    copy("table_get_derivatives", "const ", [f"    a[{i}] = d->{v.field};" for i, v in enumerate(spec.derivatives)])
    copy("table_get_indicators", "const ", [f"    a[{i}] = d->{v.field};" for i, v in enumerate(spec.indicators)])
    return "\n".join(data) + "\n", "\n".join(table) + "\n"


def _table_start(v: TableVariable) -> str:
    values = v.start if isinstance(v.start, tuple) else (v.start,)
    if v.type == "Boolean":
        return " ".join("true" if x else "false" for x in values)
    return " ".join(repr(float(x)) if v.type.startswith("Float") else str(int(x)) for x in values)


def _table_model_description(spec: TableModel, fmi_version: int, identifier: str, token: str,
                             variable_units: dict[str, str | None]) -> str:
    fmi3 = fmi_version == 3
    vr = spec.value_references
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0" if fmi3 else "2.0", "modelName": spec.name,
        ("instantiationToken" if fmi3 else "guid"): token, "description": spec.description,
        "generationTool": "cosim tests/cfmus/build.py", "variableNamingConvention": "structured",
        **({} if fmi3 else {"numberOfEventIndicators": str(len(spec.indicators))}),
    })
    state_flags = ({"canGetAndSetFMUState": "true", "canSerializeFMUState": "true"} if fmi3 else
                   {"canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
                    "canNotUseMemoryManagementFunctions": "true"})
    if "ModelExchange" in spec.interfaces:
        needed = spec.needs_completed_integrator_step
        ET.SubElement(root, "ModelExchange", {
            "modelIdentifier": identifier,
            **({"needsCompletedIntegratorStep": "true" if needed else "false"} if fmi3 else
               {"completedIntegratorStepNotNeeded": "false" if needed else "true"}),
            **state_flags})
    if "CoSimulation" in spec.interfaces:
        flags = {"modelIdentifier": identifier, "canHandleVariableCommunicationStepSize": "true", **state_flags}
        if fmi3:
            flags.update(hasEventMode="false", providesIntermediateUpdate="false")
        ET.SubElement(root, "CoSimulation", flags)

    used_units = {u for u in variable_units.values() if u is not None} | ({"s"} if fmi3 else set())
    definitions = ET.SubElement(root, "UnitDefinitions")
    for unit_name in sorted(used_units):
        unit = ET.SubElement(definitions, "Unit", {"name": unit_name})
        ET.SubElement(unit, "BaseUnit", UNITS[unit_name].base_unit_attributes())
    categories = ET.SubElement(root, "LogCategories")
    for category in LOG_CATEGORIES:
        ET.SubElement(categories, "Category", {"name": category})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stopTime": "1", "stepSize": "0.01"})

    variables = ET.SubElement(root, "ModelVariables")
    if fmi3:
        ET.SubElement(variables, "Float64", {"name": "time", "valueReference": "0", "causality": "independent",
                                             "variability": "continuous", "description": "Simulation time",
                                             "unit": "s"})
    for v in spec.variables:
        attributes = {"name": v.name, "valueReference": str(vr[v.name]), "description": v.description,
                      "causality": v.causality, "variability": v.variability}
        if v.initial is not None:
            attributes["initial"] = v.initial
        typed = {}
        if v.start is not None:
            typed["start"] = _table_start(v)
        if variable_units.get(v.name) is not None:
            typed["unit"] = variable_units[v.name]
        if v.derivative_of:
            typed["derivative"] = str(vr[v.derivative_of])
        if fmi3:
            element = ET.SubElement(variables, v.type, {**attributes, **typed})
            for d in v.dims:
                ET.SubElement(element, "Dimension", {"start": str(d)})
        else:
            scalar = ET.SubElement(variables, "ScalarVariable", attributes)
            ET.SubElement(scalar, _TABLE_TYPES[v.type][1], typed)

    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in spec.variables if v.causality == "output"]
    calculated = [v for v in spec.variables if v.initial == "calculated" and (v.causality == "output" or v.derivative_of)]

    def unknown(parent: ET.Element, tag: str, v: TableVariable, depends_on: tuple[str, ...] | None) -> None:
        attributes = {("valueReference" if fmi3 else "index"): str(vr[v.name])}
        if depends_on is not None:
            attributes["dependencies"] = " ".join(str(vr[d]) for d in depends_on)
        ET.SubElement(parent, tag, attributes)

    if fmi3:
        for v in outputs:
            unknown(structure, "Output", v, v.depends_on)
        for v in spec.derivatives:
            unknown(structure, "ContinuousStateDerivative", v, None)
        for v in calculated:
            unknown(structure, "InitialUnknown", v, None)
        for v in spec.indicators:
            unknown(structure, "EventIndicator", v, None)
    else:
        groups = ET.SubElement(structure, "Outputs")
        for v in outputs:
            unknown(groups, "Unknown", v, v.depends_on)
        if spec.derivatives:
            groups = ET.SubElement(structure, "Derivatives")
            for v in spec.derivatives:
                unknown(groups, "Unknown", v, None)
        if calculated:
            groups = ET.SubElement(structure, "InitialUnknowns")
            for v in sorted(calculated, key=lambda v: vr[v.name]):
                unknown(groups, "Unknown", v, None)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _build_table_fmu(model: str, fmi_version: int, out_dir: Path | None, units: dict[str, str] | None,
                     name: str | None) -> Path:
    spec = TABLE_MODELS[model]
    if fmi_version not in spec.fmi_versions:
        raise ValueError(f"model {model!r} is built for FMI {spec.fmi_versions}, not {fmi_version!r}")
    units = dict(units or {})
    floats = {v.name for v in spec.variables if v.type.startswith("Float")}
    problems = [f"{model} has no Float variable {k!r}" for k in units if k not in floats]
    problems += [f"unit {u!r} of {k!r} is not one of {', '.join(UNITS)}" for k, u in units.items() if u not in UNITS]
    if problems:
        raise ValueError("; ".join(problems))
    variable_units = {v.name: units.get(v.name, v.unit) for v in spec.variables}
    if name is None:
        name = f"{model}_fmi{fmi_version}" + (f"_{_digest(repr(sorted(units.items())))[:8]}" if units else "")
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise ValueError(f"FMU name {name!r} is not a C identifier")
    sources = [SOURCE_DIR / f for f in ("table_api.h", "table_core.h", f"table_fmi{fmi_version}.h", f"{model}.c")]
    key = _digest(Path(__file__).read_bytes(), *(p.read_bytes() for p in [*sources, *_glue_headers()]),
                  repr((fmi_version, name, sorted(units.items()))).encode())
    out_dir = Path(out_dir) if out_dir is not None else DEFAULT_CACHE_DIR
    fmu_path = out_dir / f"{name}-{key[:16]}" / f"{name}.fmu"
    if fmu_path.is_file():
        return fmu_path
    token = "{" + str(uuid.UUID(key[:32])) + "}"
    description = _table_model_description(spec, fmi_version, name, token, variable_units)
    data_h, table_h = _table_headers(spec, fmi_version, token)
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=fmu_path.parent) as work:
        work_dir = Path(work)
        (work_dir / "model_data.h").write_text(data_h)
        (work_dir / "model_table.h").write_text(table_h)
        library = work_dir / f"{name}.so"
        _compile(SOURCE_DIR / f"{model}.c", library, fmi_version, work_dir)
        partial = work_dir / f"{name}.fmu"
        _write_zip(partial, {
            "modelDescription.xml": description.encode(),
            f"binaries/{PLATFORM_DIR[fmi_version]}/{name}.so": library.read_bytes(),
            f"sources/{model}.c": (SOURCE_DIR / f"{model}.c").read_bytes(),
        })
        os.replace(partial, fmu_path)
    return fmu_path
