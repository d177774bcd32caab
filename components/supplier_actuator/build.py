"""Build the supplier actuator's C sources into three FMUs with gcc.

``supplier_actuator_cs2`` (FMI 2.0 co-simulation), ``supplier_actuator_me2``
(FMI 2.0 model exchange) and ``supplier_actuator_cs3`` (FMI 3.0
co-simulation) are compiled from ``src/`` at build time; :data:`VARIABLES` is
the single source of their variables: it generates the model descriptions and
the C header ``model_vars.h`` (value references, variable access), so the two
cannot disagree.  A build stamp (sha256 of the sources, this file and the
variant) in ``resources/build_stamp.txt`` keeps up-to-date FMUs.

The project registers the three as native components
(:data:`components.registry.NATIVE_ENTRIES`): ``cosim build`` builds them and
a scenario names them like any component (``fmu: supplier_actuator_cs2``).

Examples
--------
>>> from components.supplier_actuator.build import build_variant
>>> path = build_variant("supplier_actuator_me2", Path("fmus"))  # doctest: +SKIP
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["SupplierVariable", "Variant", "VARIABLES", "VARIANTS", "build_variant", "build_stamp"]

SOURCE_DIR = Path(__file__).resolve().parent / "src"
SOURCES = ("linear_actuator.h", "linear_actuator.c", "instance.h", "fmi2_glue.c", "fmi3_glue.c")
GLUE_DIR = Path(__file__).resolve().parents[1] / "common" / "fmi_c"
"""The FMI glue shared by the project's compiled FMUs; packaged into ``sources/`` beside :data:`SOURCES`."""
GLUE_SOURCES = ("fmi_glue_core.h", "fmi2_glue_common.h", "fmi3_glue_common.h", "fmi3_co_simulation_only.h")
STAMP_ARCNAME = "resources/build_stamp.txt"
_FLAGS = ("-O2", "-fPIC", "-shared", "-std=gnu11", "-fvisibility=hidden", "-Wall", "-Wextra")
_ZIP_DATE_TIME = (2020, 1, 1, 0, 0, 0)  # equal builds are byte-identical
_PLATFORM = {2: "linux64", 3: "x86_64-linux"}


@dataclass(frozen=True)
class Variant:
    """One FMU built from the sources: FMI version and interface."""

    fmi: int
    interface: str  # "CoSimulation" | "ModelExchange"

    @property
    def model_exchange(self) -> bool:
        return self.interface == "ModelExchange"


VARIANTS: dict[str, Variant] = {
    "supplier_actuator_cs2": Variant(2, "CoSimulation"),
    "supplier_actuator_me2": Variant(2, "ModelExchange"),
    "supplier_actuator_cs3": Variant(3, "CoSimulation"),
}


@dataclass(frozen=True)
class SupplierVariable:
    """A variable of the supplier actuator; ``field`` is its member of the C struct ``Actuator``."""

    name: str
    causality: str
    variability: str
    type: str  # Real | Integer | Boolean
    unit: str | None
    start: float | int | None
    description: str
    field: str
    initial: str | None = None
    depends_cs: tuple[str, ...] = ()  # outputs: direct feedthrough in co-simulation ...
    depends_me: tuple[str, ...] = ()  # ... and in model exchange (none has any)
    derivative_of: str | None = None
    only: str | None = None  # "CoSimulation" or "ModelExchange" when not in both


def _parameter(name, unit, start, description, type_="Real") -> SupplierVariable:
    return SupplierVariable(name, "parameter", "fixed", type_, unit, start, description, name)


def _input(name, unit, description) -> SupplierVariable:
    return SupplierVariable(name, "input", "continuous", "Real", unit, 0.0, description, name)


VARIABLES: tuple[SupplierVariable, ...] = (
    _parameter("F_max", "kN", 2.0, "Rod force limit"),
    _parameter("dFdt_max", "kN/s", 500.0, "Rod force rate limit"),
    _parameter("P_max", "kW", 0.5, "Mechanical power limit"),
    _parameter("f_c", "Hz", 25.0, "Force loop bandwidth: corner (order 1) or natural (order 2) frequency"),
    _parameter("order", None, 1, "Order of the force loop (1 or 2)", "Integer"),
    _parameter("zeta", "1", 0.7, "Damping ratio of the second-order loop"),
    _parameter("s_min", "mm", -800.0, "Retracted end stop, from mid-stroke"),
    _parameter("s_max", "mm", 800.0, "Extended end stop, from mid-stroke"),
    _input("F_cmd", "kN", "Rod force demand, positive in tension (pulling the rod in)"),
    _input("s", "mm", "Rod position from mid-stroke, positive extending"),
    _input("v", "mm/s", "Rod speed, positive extending"),
    SupplierVariable("F_rod", "output", "continuous", "Real", "kN", None,
                     "Delivered rod force, positive in tension", "F_rod", "calculated"),
    SupplierVariable("P_mech", "output", "continuous", "Real", "kW", None,
                     "Mechanical power delivered to the load (positive driving)", "P_mech", "calculated",
                     only="CoSimulation"),
    # model exchange: the power is F_rod * v of the current v, a feedthrough; a local keeps the
    # block free of feedthrough (which would change where the master steps it)
    SupplierVariable("P_mech", "local", "continuous", "Real", "kW", None,
                     "Mechanical power delivered to the load (positive driving)", "P_mech", "calculated",
                     only="ModelExchange"),
    SupplierVariable("limited", "output", "discrete", "Boolean", None, None,
                     "A limit (force, rate, power, stroke) acted in the last step", "limited", "calculated",
                     only="CoSimulation"),
    SupplierVariable("F_int", "local", "continuous", "Real", "kN", None, "Force loop state", "F_int",
                     "calculated", only="ModelExchange"),
    SupplierVariable("der(F_int)", "local", "continuous", "Real", "kN/s", None, "Rate of the force loop state",
                     "der_F_int", "calculated", derivative_of="F_int", only="ModelExchange"),
    SupplierVariable("dF_int", "local", "continuous", "Real", "kN/s", None,
                     "Second state of the force loop (order 2), its rate", "dF_int", "calculated",
                     only="ModelExchange"),
    SupplierVariable("der(dF_int)", "local", "continuous", "Real", "kN/s2", None,
                     "Derivative of the second state", "der_dF_int", "calculated", derivative_of="dF_int",
                     only="ModelExchange"),
)
"""Variables in value-reference order (1, 2, ...; FMI 3.0 adds ``time`` at 0)."""


def _variables(variant: Variant) -> list[SupplierVariable]:
    return [v for v in VARIABLES if v.only in (None, variant.interface)]


def _fmi_header_dir() -> Path:
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise OSError(f"the FMI headers are not in {folder}")
    return folder


def _source_files() -> dict[str, Path]:
    """The C sources by their name in the FMU's flat ``sources/`` folder."""
    return {**{s: SOURCE_DIR / s for s in SOURCES}, **{s: GLUE_DIR / s for s in GLUE_SOURCES}}


def build_stamp(name: str) -> str:
    """sha256 (hex) of everything the FMU ``name`` is built from."""
    h = hashlib.sha256()
    for part in [name.encode(), repr(VARIANTS[name]).encode(), Path(__file__).read_bytes(),
                 *(path.read_bytes() for path in _source_files().values())]:
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()


def _read_stamp(path: Path) -> str | None:
    try:
        with zipfile.ZipFile(path) as fmu:
            text = fmu.read(STAMP_ARCNAME).decode()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None
    return text.partition("sha256=")[2].split()[0] if "sha256=" in text else None


def _header(variant: Variant, token: str) -> str:
    variables = _variables(variant)
    lines = ["/* Generated by components/supplier_actuator/build.py. */",
             f'#define MODEL_TOKEN "{token}"',
             f"#define SUPPLIER_MODEL_EXCHANGE {int(variant.model_exchange)}",
             "enum { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT, CAUSALITY_LOCAL };"]
    for i, v in enumerate(variables):
        lines.append(f"#define VR_{v.field} {i + 1}u")
    for function, ctype, types in (("real_ref", "double", ("Real",)), ("int_ref", "int", ("Integer",)),
                                   ("bool_ref", "int", ("Boolean",))):
        lines.append(f"static {ctype} *{function}(Actuator *a, unsigned vr, int *causality) {{")
        lines.append("    int c = CAUSALITY_LOCAL;")
        lines.append("    (void)a;")
        lines.append(f"    {ctype} *p = NULL;")
        lines.append("    switch (vr) {")
        for v in variables:
            if v.type in types:
                lines.append(f"    case VR_{v.field}: p = &a->{v.field}; c = CAUSALITY_{v.causality.upper()}; break;")
        lines.append("    default: break;")
        lines.append("    }")
        lines.append("    if (causality) *causality = c;")
        lines.append("    return p;")
        lines.append("}")
    return "\n".join(lines) + "\n"


def _start(v: SupplierVariable) -> str:
    return repr(float(v.start)) if v.type == "Real" else str(int(v.start))


def _model_description(name: str, variant: Variant, token: str) -> str:
    from components.build import parse_unit

    fmi3 = variant.fmi == 3
    variables = _variables(variant)
    vr = {v.name: i + 1 for i, v in enumerate(variables)}
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0" if fmi3 else "2.0", "modelName": "LinearActuator",
        ("instantiationToken" if fmi3 else "guid"): token,
        "description": "Force-controlled linear actuator (supplier stand-in): force loop, rate, force, power "
                       "and stroke limits; kN, mm, tension positive",
        "generationTool": "components/supplier_actuator/build.py (gcc)",
        "variableNamingConvention": "structured",
        **({} if fmi3 else {"numberOfEventIndicators": "2" if variant.model_exchange else "0"}),
    })
    flags = ({"canGetAndSetFMUState": "true", "canSerializeFMUState": "true"} if fmi3 else
             {"canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
              "canNotUseMemoryManagementFunctions": "true"})
    if variant.model_exchange:
        ET.SubElement(root, "ModelExchange", {"modelIdentifier": name, "completedIntegratorStepNotNeeded": "true",
                                              **flags})
    else:
        cs = {"modelIdentifier": name, "canHandleVariableCommunicationStepSize": "true", **flags}
        if fmi3:
            cs.update(hasEventMode="false", providesIntermediateUpdate="false", mightReturnEarlyFromDoStep="false")
        ET.SubElement(root, "CoSimulation", cs)
    units = sorted({v.unit for v in variables if v.unit} | ({"s"} if fmi3 else set()))
    definitions = ET.SubElement(root, "UnitDefinitions")
    for unit in units:
        definitions.append(parse_unit(unit).to_xml())
    categories = ET.SubElement(root, "LogCategories")
    for category in ("logAll", "logStatusError"):
        ET.SubElement(categories, "Category", {"name": category})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stopTime": "1", "stepSize": "0.001"})

    model_variables = ET.SubElement(root, "ModelVariables")
    if fmi3:
        ET.SubElement(model_variables, "Float64", {"name": "time", "valueReference": "0", "causality": "independent",
                                                   "variability": "continuous", "unit": "s"})
    for v in variables:
        attributes = {"name": v.name, "valueReference": str(vr[v.name]), "description": v.description,
                      "causality": v.causality, "variability": v.variability}
        if v.initial:
            attributes["initial"] = v.initial
        typed = {}
        if v.start is not None:
            typed["start"] = _start(v)
        if v.unit:
            typed["unit"] = v.unit
        if v.derivative_of:
            typed["derivative"] = str(vr[v.derivative_of])
        if fmi3:
            tag = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}[v.type]
            ET.SubElement(model_variables, tag, {**attributes, **typed})
        else:
            scalar = ET.SubElement(model_variables, "ScalarVariable", attributes)
            ET.SubElement(scalar, v.type, typed)

    structure = ET.SubElement(root, "ModelStructure")
    key = "valueReference" if fmi3 else "index"  # FMI 2.0 indices equal the value references here
    outputs = [v for v in variables if v.causality == "output"]
    derivatives = [v for v in variables if v.derivative_of]
    unknowns = [v for v in variables if v.initial == "calculated" and (v.causality == "output" or v.derivative_of
                                                                        or v.name in ("F_int", "dF_int"))]
    knowns = ("F_cmd", "s", "v", "F_max", "P_max", "s_min", "s_max")

    def unknown(parent, tag, v, depends):
        attributes = {key: str(vr[v.name])}
        if depends is not None:
            attributes["dependencies"] = " ".join(str(vr[d]) for d in depends)
        ET.SubElement(parent, tag, attributes)

    if fmi3:
        for v in outputs:
            unknown(structure, "Output", v, v.depends_me if variant.model_exchange else v.depends_cs)
        for v in unknowns:
            unknown(structure, "InitialUnknown", v, knowns)
    else:
        group = ET.SubElement(structure, "Outputs")
        for v in outputs:
            unknown(group, "Unknown", v, v.depends_me if variant.model_exchange else v.depends_cs)
        if derivatives:
            group = ET.SubElement(structure, "Derivatives")
            for v in derivatives:
                unknown(group, "Unknown", v, None)
        group = ET.SubElement(structure, "InitialUnknowns")
        for v in sorted(unknowns, key=lambda v: vr[v.name]):
            unknown(group, "Unknown", v, None if v.derivative_of else knowns)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _compile(variant: Variant, generated: Path, library: Path) -> None:
    gcc = shutil.which("gcc")
    if gcc is None:
        raise OSError("gcc is needed to build the supplier actuator FMUs and was not found on PATH")
    command = [gcc, *_FLAGS, f"-DFMI_VERSION={variant.fmi}", f"-I{generated}", f"-I{SOURCE_DIR}",
               f"-I{GLUE_DIR}", f"-I{_fmi_header_dir()}", "-o", str(library), str(SOURCE_DIR / f"fmi{variant.fmi}_glue.c"),
               str(SOURCE_DIR / "linear_actuator.c"), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise OSError(f"compiling the supplier actuator failed:\n{' '.join(command)}\n{result.stderr}")


def build_variant(name: str, out_dir: Path, force: bool = False) -> Path:
    """Build ``out_dir/<name>.fmu`` unless it is up to date.

    Parameters
    ----------
    name : str
        A key of :data:`VARIANTS`.
    out_dir : Path
        Destination folder.
    force : bool
        Build even when the stamp matches.

    Returns
    -------
    Path
        The FMU, replaced atomically after a successful build.

    Raises
    ------
    ValueError
        Unknown variant.
    OSError
        gcc is missing or the compilation failed.
    """
    if name not in VARIANTS:
        raise ValueError(f"unknown supplier actuator variant {name!r}; known: {sorted(VARIANTS)}")
    variant = VARIANTS[name]
    target = Path(out_dir) / f"{name}.fmu"
    stamp = build_stamp(name)
    if not force and _read_stamp(target) == stamp:
        return target
    token = "{" + str(uuid.UUID(stamp[:32])) + "}"
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"{name}-") as work:
        work_dir = Path(work)
        (work_dir / "model_vars.h").write_text(_header(variant, token))
        library = work_dir / f"{name}.so"
        _compile(variant, work_dir, library)
        entries = {
            "modelDescription.xml": _model_description(name, variant, token).encode(),
            f"binaries/{_PLATFORM[variant.fmi]}/{name}.so": library.read_bytes(),
            STAMP_ARCNAME: f"sha256={stamp}\ncomponent={name}\n".encode(),
            **{f"sources/{s}": path.read_bytes() for s, path in _source_files().items()},
            "sources/model_vars.h": (work_dir / "model_vars.h").read_bytes(),  # the sources build on their own
        }
        handle, partial = tempfile.mkstemp(prefix=f".{name}-", suffix=".tmp", dir=target.parent)
        os.close(handle)
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
                for arcname, data in entries.items():
                    info = zipfile.ZipInfo(arcname, _ZIP_DATE_TIME)
                    info.compress_type = zipfile.ZIP_DEFLATED
                    info.external_attr = (0o755 if arcname.endswith(".so") else 0o644) << 16
                    zf.writestr(info, data)
            os.replace(partial, target)
        finally:
            Path(partial).unlink(missing_ok=True)
    return target
