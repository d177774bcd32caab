"""Hostile and malformed inputs, all in one place, each through the command line.

Every case states its one-line message and its exit code: 2 for a user error
(nothing runs, no output folder, no traceback) and 1 for a run that failed
(``summary.json`` says what, ``results.csv`` keeps every row computed
before the failure).  Many of these have a detailed test elsewhere
(test_scenario, test_system, test_fmu_loading, test_master, test_isolation);
here the point is the whole list, end to end.

Scenario texts use the FMUs that the ``files`` fixture puts beside them:
gain.fmu, lag.fmu, adder.fmu, faulty.fmu, doomed.fmu and broken variants.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from cosim.cli import main
from tests.cfmus.build import bad_fmus, build_fmu
from tests.conftest import rewrite_model_description

USER, FAILED = 2, 1
EXP = "experiment: {stop: 1.0, step: 0.1}\n"


@dataclass(frozen=True)
class Case:
    """One hostile input: files to write, the command, and what must come out."""

    id: str
    argv: tuple[str, ...]  # "{dir}" is the case's folder
    code: int
    message: str  # expected in the first stderr line, after "cosim: error: "
    files: dict[str, str | bytes] = field(default_factory=dict)
    rows: int | None = None  # lines of results.csv (header included) of a failed run
    absent: tuple[str, ...] = ()  # files that must not exist afterwards


def scenario_case(id: str, text: str, message: str, code: int = USER, command: str = "validate", **kw) -> Case:
    argv = (command, "{dir}/s.yaml") + (("--out", "{dir}/out", "--no-plots") if command == "run" else ())
    return Case(id, argv, code, message, {"s.yaml": text}, **kw)


def run_case(id: str, text: str, message: str, rows: int | None, code: int = FAILED) -> Case:
    return scenario_case(id, text, message, code, "run", rows=rows)


def fmu_case(id: str, fmu: str, message: str) -> Case:
    return scenario_case(id, EXP + f"components:\n  p: {{fmu: {fmu}}}\n", message)


GAIN = EXP + "components:\n  g: {fmu: gain.fmu, parameters: {k: 2.0}}\n"
RING = EXP + "components:\n  g: {fmu: gain.fmu}\n  l: {fmu: lag.fmu}\nconnections: [l.y -> g.u, g.y -> l.u]\n"


def doomed(mode: int, extra: str = "") -> str:
    return EXP + ("components:\n  g: {fmu: gain.fmu, parameters: {u: 1.0}}\n"
                  f"  d: {{fmu: doomed.fmu, isolate: true{extra}, parameters: {{fail_time: 0.45, mode: {mode}}}}}\n"
                  "connections: [g.y -> d.u]\n")


def faulty(mode: int) -> str:
    return EXP + ("components:\n  g: {fmu: gain.fmu, parameters: {u: 1.0}}\n"
                  f"  f: {{fmu: faulty.fmu, parameters: {{fail_time: 0.45, mode: {mode}}}}}\n"
                  "connections: [g.y -> f.u]\n")


BOMB = "\n".join(["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"] +
                 [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)])

CASES = [
    # -- scenario syntax and schema ---------------------------------------------------------
    scenario_case("yaml-syntax", "experiment: {stop: 1, step: 0.1\n", "s.yaml:2: YAML syntax error"),
    scenario_case("python-object-tag", "!!python/object/apply:os.system ['touch {dir}/pwned']\n",
                  "s.yaml:1: refused YAML: could not determine a constructor", absent=("pwned",)),
    scenario_case("alias-bomb", BOMB, "s.yaml: document too large (alias expansion?)"),
    scenario_case("empty-file", "", "s.yaml:1: the scenario is empty"),
    Case("not-utf8", ("validate", "{dir}/s.yaml"), USER, "s.yaml: cannot read the scenario",
         {"s.yaml": b"\xff\xfe\x00binary\x80"}),
    Case("missing-scenario", ("validate", "{dir}/nothere.yaml"), USER, "nothere.yaml: no such scenario file"),
    Case("scenario-is-a-folder", ("validate", "{dir}"), USER, ": cannot read the scenario: [Errno 21] Is a directory"),
    scenario_case("top-level-list", "[1, 2]\n", "s.yaml:1: the scenario must be a mapping, not list"),
    scenario_case("unknown-key", GAIN + "extra: 1\n", "s.yaml:4: unknown key 'extra' in the scenario"),
    scenario_case("duplicate-key", GAIN + "  g: {fmu: gain.fmu}\n", "s.yaml:4: duplicate key 'g' (first at line 3)"),
    scenario_case("step-is-a-string", GAIN.replace("step: 0.1", "step: '0.1'"),
                  "s.yaml:1: experiment.step must be a number, not '0.1'"),
    scenario_case("negative-step", GAIN.replace("step: 0.1", "step: -0.1"),
                  "s.yaml:1: experiment.step must be positive, not -0.1"),
    scenario_case("nan-step", GAIN.replace("step: 0.1", "step: .nan"), "s.yaml:1: experiment.step must be finite, not nan"),
    scenario_case("stop-before-start", GAIN.replace("stop: 1.0", "start: 2.0, stop: 1.0"),
                  "s.yaml:1: experiment.stop (1) must be after start (2)"),
    scenario_case("stop-off-the-grid", GAIN.replace("stop: 1.0", "stop: 1.05"),
                  "s.yaml:1: experiment.stop - start (1.05 s) is not a whole number of steps of 0.1 s"),
    scenario_case("step-below-1ns", GAIN.replace("step: 0.1", "step: 1.0e-10"),
                  "s.yaml:1: experiment.step (1e-10 s) is below the 1 ns time resolution"),
    scenario_case("impossible-rate", GAIN.replace("{fmu: gain.fmu,", "{fmu: gain.fmu, step: 0.25,"),
                  "s.yaml:3: component 'g': step 0.25 s is not an integer multiple of the base step 0.1 s"),
    scenario_case("nan-parameter", GAIN.replace("k: 2.0", "k: .nan"), "s.yaml:3: parameter 'g.k' must be finite, not nan"),
    scenario_case("inf-in-a-list", GAIN.replace("k: 2.0", "k: [1.0, .inf]"),
                  "s.yaml:3: parameter 'g.k' element 2 must be finite, not inf"),
    scenario_case("mapping-parameter", GAIN.replace("k: 2.0", "k: {x: 1}"),
                  "s.yaml:3: parameter 'g.k' must be a number, boolean, string or list of numbers"),
    scenario_case("wrong-type", GAIN.replace("k: 2.0", "k: fast"),
                  "s.yaml:3: component 'g': 'k' is of type Real; 'fast' does not fit"),
    scenario_case("unknown-parameter", GAIN.replace("k: 2.0", "kk: 2.0"),
                  "s.yaml:3: component 'g': no variable 'kk' (did you mean 'k'?)"),
    scenario_case("connection-to-unknown-component", GAIN + "connections: [g.y -> gg.u]\n",
                  "s.yaml:4: connection 'g.y -> gg.u': unknown component 'gg' (did you mean 'g'?)"),
    scenario_case("connection-into-an-output", RING.replace("g.y -> l.u", "g.y -> l.y"),
                  "s.yaml:5: connection 'g.y -> l.y': 'l.y' is an output, not an input"),
    scenario_case("two-sources", RING.replace("g.y -> l.u]", "g.y -> l.u, l.x -> l.u]"),
                  "s.yaml:5: input 'l.u' has two sources: 'g.y' (line 5) and 'l.x'"),
    scenario_case("incompatible-units", EXP + "components:\n  a: {fmu: gain_N.fmu}\n  b: {fmu: gain_m.fmu}\n"
                  "connections: [a.y -> b.u]\n",
                  "s.yaml:5: connection 'a.y -> b.u': incompatible units 'N' (kg.m.s-2) and 'm' (m)"),
    scenario_case("slice-mismatch", RING.replace("[l.y -> g.u, g.y -> l.u]", "\n  - l.y[1:3] -> g.u[1:2]"),
                  "s.yaml:6: connection 'l.y[1:3] -> g.u[1:2]': 3 source elements but 2 destination elements"),
    scenario_case("event-off-the-grid", GAIN + "events: [{time: 0.55, set: {g.k: 1.0}}]\n",
                  "s.yaml:4: event time 0.55 s is not on the base step grid (0.1 s)"),
    scenario_case("event-outside-the-run", GAIN + "events: [{time: 3.0, set: {g.k: 1.0}}]\n",
                  "s.yaml:4: event time 3 s is outside the experiment [0, 1] s"),
    scenario_case("event-on-a-fixed-parameter", RING + "events: [{time: 0.5, set: {l.x0: 1.0}}]\n",
                  "s.yaml:6: event at t=0.5: 'l.x0' is a fixed parameter; only inputs and tunable parameters"),
    scenario_case("isolate-not-a-boolean", GAIN.replace("{fmu: gain.fmu,", "{fmu: gain.fmu, isolate: 1,"),
                  "s.yaml:3: component 'g': isolate must be true or false, not 1"),
    scenario_case("timeout-without-isolation", GAIN.replace("{fmu: gain.fmu,", "{fmu: gain.fmu, timeout: 5,"),
                  "s.yaml:3: component 'g': timeout needs 'isolate: true'"),
    scenario_case("loop-without-state-saving", EXP + "components:\n  g: {fmu: gain_nostate.fmu}\n"
                  "  a: {fmu: adder_nostate.fmu}\nconnections: [g.y -> a.u1, a.y -> g.u]\n",
                  "s.yaml:5: algebraic loop a.y -> g.u ~> g.y -> a.u1 ~> a.y: cannot be solved because 'a', 'g' "
                  "cannot save and restore its state"),
    scenario_case("every-zero", GAIN + "results: {every: 0}\n", "s.yaml:4: results.every must be a positive integer, not 0"),
    # -- command-line arguments --------------------------------------------------------------
    Case("stop-argument-off-the-grid", ("run", "{dir}/s.yaml", "--stop", "0.333", "--out", "{dir}/out"), USER,
         "s.yaml: --stop 0.333 is not a grid point after the start time", {"s.yaml": GAIN}),
    Case("realtime-factor-zero", ("run", "{dir}/s.yaml", "--realtime", "0", "--out", "{dir}/out"), USER,
         "s.yaml: --realtime 0: the factor must be a positive number", {"s.yaml": GAIN}),
    # -- FMU files ------------------------------------------------------------------------------
    fmu_case("fmu-not-a-zip", "not_a_zip.fmu", "not an FMU: the file is not a zip archive (corrupt or truncated?)"),
    fmu_case("fmu-truncated", "truncated.fmu", "not an FMU: the file is not a zip archive (corrupt or truncated?)"),
    fmu_case("fmu-without-description", "no_model_description.fmu", "has no modelDescription.xml"),
    fmu_case("fmu-bad-xml", "bad_xml.fmu", "modelDescription.xml cannot be read"),
    fmu_case("fmu-zip-slip", "zip_slip.fmu", "archive member '../../evil.txt' would be extracted outside the "
             "extraction folder; refusing this FMU"),
    fmu_case("fmu-for-another-platform", "no_linux_binary.fmu", "no binary for this platform"),
    fmu_case("fmu-missing", "nothere.fmu", "nothere.fmu: no such file"),
    fmu_case("fmu-is-a-folder", "folder.fmu", "folder.fmu: is a folder, not an FMU file"),
    fmu_case("unknown-project-component", "no_such_block", "component 'p': unknown component 'no_such_block'"),
    # -- FMUs that fail while running ------------------------------------------------------------
    run_case("fmu-foreign-guid", EXP + "components:\n  p: {fmu: gain_guid.fmu}\n", "component 'p', fmi2Instantiate, at t=0 s: Failed to "
             "instantiate model (FMU log: [error/logStatusError] fmi2Instantiate: GUID does not match", 1),
    run_case("fmu-corrupt-binary", EXP + "components:\n  p: {fmu: gain_junk.fmu}\n", "gain_junk.fmu: cannot load the binary: Failed to load shared "
             "library", 1),
    run_case("unreachable-initial-pose", "experiment: {stop: 0.01, step: 0.001}\ncomponents:\n"
             "  plant: {fmu: mss_plant, isolate: true, parameters: {x0: 100.0}}\n",
             "component 'plant', fmi2ExitInitializationMode, at t=0 s: returned status 'fatal'", 1),
    run_case("fmu-returns-error", faulty(0), "component 'f', fmi2DoStep, at t=0.4 s: returned status 'error'", 6),
    run_case("fmu-returns-nan", faulty(1), "component 'f', get output, variable 'y', at t=0.5 s: output is nan", 7),
    run_case("fmu-discards", faulty(2), "component 'f', fmi2DoStep, at t=0.4 s: discarded the step", 6),
    run_case("fmu-setreal-error", faulty(3), "component 'f', fmi2SetReal, variable 'u', at t=0.5 s: returned status "
             "'error'", 7),
    run_case("fmu-segfaults", doomed(0), "component 'd', fmi2DoStep, at t=0.4 s: the FMU's process died of SIGSEGV", 6),
    run_case("fmu-aborts", doomed(1), "component 'd', fmi2DoStep, at t=0.4 s: the FMU's process died of SIGABRT", 6),
    run_case("fmu-hangs", doomed(2, ", timeout: 0.3"), "component 'd', fmi2DoStep, at t=0.4 s: did not return within "
             "0.3 s (timeout)", 6),
    run_case("fmu-calls-exit", doomed(3), "component 'd', fmi2DoStep, at t=0.4 s: the FMU's process exited with code 3", 6),
    # x = x + 1 has no solution; the loop solver must say so
    run_case("loop-without-solution", EXP + "components:\n  g: {fmu: gain.fmu, parameters: {k: 1.0, offset: 1.0}}\n"
             "  a: {fmu: adder.fmu, parameters: {k2: 0.0}}\nconnections: [g.y -> a.u1, a.y -> g.u]\n",
             "algebraic loop a.y -> g.u ~> g.y -> a.u1 ~> a.y did not converge in 50 iterations", 1),
    # -- sweep and tune files ------------------------------------------------------------------------
    Case("grid-unknown-component", ("sweep", "{dir}/s.yaml", "--grid", "{dir}/g.yaml", "--out", "{dir}/out"), USER,
         "g.yaml:1: grid: unknown component 'gg' (did you mean 'g'?)", {"s.yaml": GAIN, "g.yaml": "grid: {gg.k: [1]}\n"}),
    Case("grid-python-object", ("sweep", "{dir}/s.yaml", "--grid", "{dir}/g.yaml", "--out", "{dir}/out"), USER,
         "g.yaml:1: refused YAML: could not determine a constructor", {"s.yaml": GAIN,
                                                                        "g.yaml": "!!python/object/apply:os.getcwd []\n"}),
    Case("grid-set-does-not-fit", ("sweep", "{dir}/s.yaml", "--grid", "{dir}/g.yaml", "--out", "{dir}/out"), USER,
         "s.yaml: run 2 (g.kk=1.0): component 'g': no variable 'kk' (did you mean 'k'?)",
         {"s.yaml": GAIN, "g.yaml": "runs: [{g.k: 1.0}, {g.kk: 1.0}]\n"}),
    Case("tune-empty-bounds", ("tune", "{dir}/s.yaml", "--spec", "{dir}/t.yaml", "--out", "{dir}/out"), USER,
         "t.yaml:1: parameters: 'g.k': max (1) must be above min (1)",
         {"s.yaml": GAIN, "t.yaml": "parameters: {g.k: {min: 1, max: 1}}\nconstraints: [{signal: g.y, abs: 1}]\n"}),
]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    """Every FMU the cases name, good and broken, in one folder."""
    d = tmp_path_factory.mktemp("fmus")
    cache = tmp_path_factory.mktemp("fmu-cache")
    for name, model, kw in (("gain", "Gain", {}), ("lag", "Lag", {}), ("adder", "Adder2", {}),
                            ("faulty", "Faulty", {}), ("doomed", "Doomed", {}),
                            ("gain_N", "Gain", {"units": {"y": "N"}}), ("gain_m", "Gain", {"units": {"u": "m"}})):
        shutil.copy(build_fmu(model, out_dir=cache, **kw), d / f"{name}.fmu")
    for src, dst in (("gain", "gain_nostate"), ("adder", "adder_nostate")):
        rewrite_model_description(shutil.copy(d / f"{src}.fmu", d / f"{dst}.fmu"),
                                  'canGetAndSetFMUstate="true"', 'canGetAndSetFMUstate="false"')
    rewrite_model_description(shutil.copy(d / "gain.fmu", d / "gain_guid.fmu"), 'guid="{', 'guid="{0')
    with zipfile.ZipFile(d / "gain.fmu") as zin, zipfile.ZipFile(d / "gain_junk.fmu", "w") as zout:
        for item in zin.infolist():
            zout.writestr(item, b"\x7fELF but not really" if item.filename.endswith(".so") else zin.read(item))
    for kind, path in bad_fmus(tmp_path_factory.mktemp("bad")).items():
        shutil.copy(path, d / f"{kind}.fmu")
    return d


def prepare(case: Case, fmus: Path, folder: Path) -> list[str]:
    for f in fmus.iterdir():
        shutil.copy(f, folder / f.name)
    (folder / "folder.fmu").mkdir()
    for name, content in case.files.items():
        content = content.replace("{dir}", str(folder)) if isinstance(content, str) else content
        (folder / name).write_bytes(content.encode() if isinstance(content, str) else content)
    return [a.replace("{dir}", str(folder)) for a in case.argv]


def check(case: Case, folder: Path, code: int, err: str) -> None:
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert code == case.code, err
    assert lines and lines[0].startswith("cosim: error: ") and case.message in lines[0], lines
    if case.argv[0] == "run":
        assert str(folder / "s.yaml") in lines[0], lines  # the scenario the error came from
    if case.code == USER:
        assert len(lines) == 1, err  # one problem, one line
        assert not (folder / "out").exists()  # nothing ran
    if case.rows is not None:
        summary = json.loads((folder / "out" / "summary.json").read_text())
        assert summary["status"] == "failed" and summary["error"]["message"] in lines[0]
        assert len((folder / "out" / "results.csv").read_text().splitlines()) == case.rows
    for name in case.absent:
        assert not (folder / name).exists()
    assert not (folder.parent / "evil.txt").exists() and not (folder / "evil.txt").exists()


def test_there_are_at_least_thirty_cases():
    assert len(CASES) >= 30 and len({c.id for c in CASES}) == len(CASES)


# Known gaps: cases whose check is expected to fail until the framework handles them.
_KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.xfail(reason=_KNOWN_GAPS[c.id], strict=True))
                                  if c.id in _KNOWN_GAPS else c for c in CASES], ids=[c.id for c in CASES])
def test_hostile_input(case, fmus, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    argv = prepare(case, fmus, tmp_path)
    code = main(argv)
    check(case, tmp_path, code, capsys.readouterr().err)


@pytest.mark.parametrize("case", [c for c in CASES if c.id in ("python-object-tag", "fmu-zip-slip", "fmu-segfaults",
                                                               "grid-unknown-component")],
                         ids=lambda c: c.id)
def test_hostile_input_in_a_real_process(case, fmus, tmp_path):
    """The same through the installed entry point's code path: a process, its exit status, its stderr."""
    argv = prepare(case, fmus, tmp_path)
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", *argv], capture_output=True, text=True, timeout=120,
                          env={**__import__("os").environ, "COSIM_CACHE": str(tmp_path / "cache")})
    check(case, tmp_path, proc.returncode, proc.stderr)
