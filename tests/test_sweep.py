"""Sweeps: grid files, one folder per run, the aggregate table, local pool and Dask.

Reference values: a Lag with u = 0 and x(0) = 1 decays as y(t) = exp(a t)
exactly (its doStep is the exact zero-order-hold solution), so every run's
final value is known in closed form.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.errors import CosimError, ScenarioError
from cosim.scenario import load_scenario, parse_scenario
from cosim.sweep import DaskExecutor, LocalExecutor, load_grid, parse_grid, scenario_with, sweep

SCENARIO = """
    experiment: {stop: 1.0, step: 0.01}
    components:
      l: {fmu: l.fmu, parameters: {x0: 1.0, u: 0.0, a: -1.0}}
      g: {fmu: g.fmu, parameters: {k: 2.0}}
    connections: [l.y -> g.u]
    results: {report: "tests.helpers.reports:final_values"}
"""


@pytest.fixture
def lag_scenario(cfmu, scenario):
    cfmu("Lag", 2, as_="l.fmu")
    cfmu("Gain", 2, as_="g.fmu")
    return scenario(SCENARIO)


def table(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


BASE = parse_scenario("experiment: {stop: 1, step: 0.1}\ncomponents: {l: {fmu: l.fmu}, g: {fmu: g.fmu}}\n")


def test_grid_is_the_cartesian_product_in_file_order():
    sets = parse_grid("grid:\n  l.a: [-1, -2]\n  g.k: [1, 2, 3]\nfixed: {experiment.stop: 2.0}\n", BASE)
    assert sets == [(("experiment.stop", 2.0), ("l.a", a), ("g.k", k)) for a in (-1, -2) for k in (1, 2, 3)]


def test_listed_runs_combine_with_the_grid():
    sets = parse_grid("runs:\n  - {l.x0: [1.0]}\n  - {l.x0: 2.0, experiment.step: 0.05}\ngrid: {g.k: [1, 2]}\n", BASE)
    assert sets == [(("l.x0", [1.0]), ("g.k", 1)), (("l.x0", [1.0]), ("g.k", 2)),
                    (("l.x0", 2.0), ("experiment.step", 0.05), ("g.k", 1)),
                    (("l.x0", 2.0), ("experiment.step", 0.05), ("g.k", 2))]


@pytest.mark.parametrize("text, message", [
    ("grid: {lag.a: [1]}", "<grid>:1: grid: unknown component 'lag'"),
    ("grid: {l.a: []}", "<grid>:1: grid: 'l.a' needs a non-empty list of values, not []"),
    ("grid: {l.a: 3}", "<grid>:1: grid: 'l.a' needs a non-empty list of values, not 3"),
    ("grid:\n  l.a: [1, .nan]", "<grid>:2: grid: 'l.a' must be finite, not nan"),
    ("grid:\n  l.a: [1, {x: 1}]", "<grid>:2: grid: 'l.a' must be a number, boolean, string or list of numbers"),
    ("grid: {experiment.stp: [1]}", "<grid>:1: grid: unknown experiment key 'stp'"),
    ("grid: {a: [1]}", "<grid>:1: grid: 'a' is not 'component.parameter' or 'experiment.<key>'"),
    ("fixed: {l.a: 1}\ngrid:\n  l.a: [1, 2]", "<grid>:3: grid: 'l.a' is also set in 'fixed'"),
    ("fixed: {l.a: 1}", "<grid>:1: the grid file needs 'grid' (values to combine) or 'runs'"),
    ("grid: {l.a: [1]}\nextra: 1", "<grid>:2: unknown key 'extra' (allowed: fixed, grid, runs)"),
    ("runs: [3]", "<grid>:1: runs: item 1 must be a non-empty mapping, not 3"),
    ("runs: {l.a: 1}", "<grid>:1: runs must be a non-empty list"),
    ("[1, 2]", "<grid>:1: a grid file is a mapping"),
    ("grid: {l.a: [1}", "<grid>:1: YAML syntax error"),
    ("grid: !!python/object/apply:os.system [true]", "<grid>:1: refused YAML: could not determine a constructor"),
    ("grid: {l.a: [1]}\ngrid: {l.a: [2]}", "<grid>:2: duplicate key 'grid' (first at line 1)"),
    ("\n".join(["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
               + [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)]),
     "<grid>: document too large (alias expansion?)"),
])
def test_bad_grid_files_are_refused_with_their_line(text, message):
    with pytest.raises(ScenarioError) as info:
        parse_grid(text, BASE)
    assert any(str(p).startswith(message) for p in info.value.problems), info.value.problems


def test_grid_of_a_typo_suggests_the_component():
    with pytest.raises(ScenarioError, match=r"unknown component 'll' \(did you mean 'l'\?\)"):
        parse_grid("grid: {ll.a: [1]}", BASE)


def test_scenario_with_rechecks_the_changed_scenario(lag_scenario):
    s = scenario_with(lag_scenario, [("experiment.stop", 0.5), ("g.k", 3.0), ("l.x0", [2.0])])
    assert s.experiment.stop == 0.5 and s.components["g"].parameters["k"] == 3.0
    assert s.components["l"].parameters == {"x0": [2.0], "u": 0.0, "a": -1.0}
    with pytest.raises(ScenarioError, match="not a whole number of steps"):
        scenario_with(lag_scenario, [("experiment.stop", 0.505)])


def test_sweep_writes_one_folder_per_run_and_the_table(lag_scenario, tmp_path):
    sets = parse_grid("grid:\n  l.a: [-1.0, -2.0, -0.5]\nfixed: {experiment.stop: 2.0}\n", load_scenario(lag_scenario))
    with LocalExecutor(2) as executor:
        result = sweep(lag_scenario, sets, tmp_path / "sw", executor)
    assert result.ok and result.counts == {"completed": 3}
    rows = table(tmp_path / "sw" / "sweep.csv")
    assert [r["folder"] for r in rows] == ["run-0001", "run-0002", "run-0003"]
    assert list(rows[0])[:9] == ["run", "folder", "experiment.stop", "l.a", "status", "steps", "end_time",
                                 "wall_time_s", "worker"]
    for r, a in zip(rows, (-1.0, -2.0, -0.5)):
        assert float(r["l.a"]) == a and r["status"] == "completed" and r["steps"] == "200"
        assert float(r["l.y"]) == pytest.approx(math.exp(2.0 * a), rel=1e-12)  # the report's metric
        assert float(r["g.y"]) == pytest.approx(2.0 * math.exp(2.0 * a), rel=1e-12)
        s = json.loads((tmp_path / "sw" / r["folder"] / "summary.json").read_text())
        assert s["status"] == "completed" and s["end_time"] == 2.0
        assert int(r["worker"].rpartition(":")[2]) != os.getpid()
    plan = json.loads((tmp_path / "sw" / "sweep.json").read_text())
    assert plan["runs"][1] == {"run": 2, "folder": "run-0002", "parameters": {"experiment.stop": 2.0, "l.a": -2.0}}


def test_a_bad_parameter_set_stops_the_sweep_before_any_run(lag_scenario, tmp_path):
    sets = parse_grid("runs:\n  - {g.k: 1.0}\n  - {g.kk: 1.0}\n  - {experiment.stop: 0.333}\n",
                      load_scenario(lag_scenario))
    with pytest.raises(ScenarioError) as info:
        sweep(lag_scenario, sets, tmp_path / "sw", LocalExecutor(1))
    msgs = [p.message for p in info.value.problems]
    assert msgs[0].startswith("run 2 (g.kk=1.0): component 'g': no variable 'kk' (did you mean 'k'?)")
    assert msgs[1].startswith("run 3 (experiment.stop=0.333): experiment.stop - start (0.333 s) is not a whole")
    assert len(msgs) == 2 and not (tmp_path / "sw").exists()


def test_a_run_whose_process_dies_fails_alone(cfmu, scenario, tmp_path):
    """A segfault in a non-isolated FMU takes its pool process down; the sweep goes on."""
    cfmu("Doomed", 2, as_="d.fmu")
    path = scenario("""
        experiment: {stop: 0.5, step: 0.01}
        components:
          d: {fmu: d.fmu, parameters: {mode: 0}}
    """)
    sets = parse_grid("grid: {d.fail_time: [10.0, 0.25, 10.0]}", load_scenario(path))
    with LocalExecutor(2) as executor:
        result = sweep(path, sets, tmp_path / "sw", executor)
    assert [r["status"] for r in result.rows] == ["completed", "failed", "completed"]
    assert "the run's process died" in result.rows[1]["error"]
    lost = json.loads((tmp_path / "sw" / "run-0002" / "summary.json").read_text())
    assert lost["status"] == "failed" and "process died" in lost["error"]["message"]


def test_dask_local_cluster_gives_the_same_table(lag_scenario, tmp_path):
    distributed = pytest.importorskip("distributed")
    sets = load_grid(_write(tmp_path / "g.yaml", "grid: {l.a: [-1.0, -3.0], g.k: [1.0, 4.0]}"),
                     load_scenario(lag_scenario))
    with LocalExecutor(2) as executor:
        local = sweep(lag_scenario, sets, tmp_path / "local", executor)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster:
        executor = DaskExecutor(cluster.scheduler_address)
        try:
            remote = sweep(lag_scenario, sets, tmp_path / "dask", executor)
        finally:
            executor.close()
    assert remote.ok and len(remote.rows) == 4
    for a, b in zip(local.rows, remote.rows):
        assert a["parameters"] == b["parameters"] and a["metrics"] == b["metrics"]
    assert all(int(r["worker"].rpartition(":")[2]) != os.getpid() for r in remote.rows)
    assert remote.rows[3]["metrics"]["g.y"] == pytest.approx(4.0 * math.exp(-3.0), rel=1e-12)


def test_unreachable_scheduler_is_a_user_error():
    pytest.importorskip("distributed")
    with pytest.raises(CosimError, match=r"^cannot reach the Dask scheduler at tcp://127.0.0.1:9: ") as info:
        DaskExecutor("tcp://127.0.0.1:9", timeout=0.5)
    assert info.value.user_error and "\n" not in str(info.value)


def test_cli_exit_codes(cfmu, lag_scenario, tmp_path, capsys):
    grid = _write(tmp_path / "g.yaml", "grid: {l.a: [-1.0, -2.0]}")
    assert main(["sweep", str(lag_scenario), "--grid", str(grid), "--out", str(tmp_path / "ok"), "-j", "2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("scenario: 2 runs on local pool of 2 processes in ") and "2 completed" in out
    cfmu("Faulty", 2, as_="f.fmu")
    failing = _write(tmp_path / "f.yaml", "experiment: {stop: 1.0, step: 0.1}\ncomponents:\n  f: {fmu: f.fmu}\n")
    grid = _write(tmp_path / "fg.yaml", "grid: {f.fail_time: [2.0, 0.45]}")
    assert main(["sweep", str(failing), "--grid", str(grid), "--out", str(tmp_path / "bad"), "-q"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("cosim: run 2 (f.fail_time=0.45) failed: component 'f', fmi2DoStep, at t=0.4 s")
    assert main(["sweep", str(failing), "--grid", str(tmp_path / "none.yaml"), "-q"]) == 2
    assert capsys.readouterr().err == f"cosim: error: {tmp_path / 'none.yaml'}: no such grid file\n"


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path
