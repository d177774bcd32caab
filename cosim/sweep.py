"""Sweeps and test matrices: many runs of one scenario, in parallel.

``cosim sweep SCENARIO --grid GRID.yaml --out DIR`` runs the scenario once per
parameter set, each run in its own folder ``DIR/run-0001`` ..., and writes
the table ``DIR/sweep.csv``: one row per run with its parameters, its status,
steps, end time, wall time, error and the metrics of its ``summary.json``.

The grid file
-------------
.. code-block:: yaml

    grid:                            # every combination (cartesian product)
      aero.mach: [0.2, 0.4, 0.6]
      plant.store_mass: [4.0, 5.0]
    runs:                            # and/or an explicit list of parameter sets
      - {plant.q0: [0, 0.1, 0, 0, 0, 0]}
      - {plant.q0: [0, 0.2, 0, 0, 0, 0], experiment.stop: 1.0}
    fixed: {experiment.stop: 2.0}    # set in every run

Keys are ``component.parameter`` (a list sets an array parameter, as in the
scenario) or ``experiment.<key>`` (``stop``, ``step``, ...).  With both
``grid`` and ``runs``, every listed run is combined with every grid point (a
test matrix: configurations x conditions).  A key may appear in only one of
``grid``, ``runs`` and ``fixed``.  Every parameter set is validated like a
scenario before anything runs; a bad one is reported with its run number.

Where the runs go
-----------------
:class:`LocalExecutor` runs them in a pool of processes on this machine
(default: one per core); a run whose process dies (a crash in a
non-isolated FMU) is retried alone once and then reported as failed, and
the other runs go on.  :class:`DaskExecutor` hands them to a Dask
distributed scheduler (``--scheduler tcp://host:8786``; ``pip install
cosim[distributed]``).  Dask workers must see the scenario, its FMUs and the
output folder at the same paths (a shared file system).  :mod:`cosim.tune`
evaluates its candidates through the same executors.
"""

from __future__ import annotations

import csv
import difflib
import itertools
import json
import math
import os
import sys
import time as _time
from collections import deque
from contextlib import contextmanager
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence

import yaml

from .errors import CosimError, Problem, ScenarioError
from .scenario import Scenario, compose_yaml, load_scenario, parse_scenario

__all__ = [
    "RunTask", "ParameterSet", "SweepResult", "LocalExecutor", "DaskExecutor", "make_executor",
    "load_grid", "parse_grid", "scenario_with", "run_task", "sweep", "plan", "EXPERIMENT_KEYS",
]

EXPERIMENT_KEYS = ("start", "stop", "step", "algorithm", "loop_tolerance", "loop_max_iterations",
                   "init_max_iterations")
_MAX_RUNS = 100_000

#: A parameter set: ``(("comp.param", value), ...)`` in the grid file's order.
ParameterSet = tuple[tuple[str, Any], ...]


# -- grid files ----------------------------------------------------------------------

def _value_problem(value) -> str | None:
    if isinstance(value, bool) or isinstance(value, str):
        return None
    if isinstance(value, (int, float)):
        return None if math.isfinite(value) else f"must be finite, not {value}"
    if isinstance(value, list) and value and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                 for v in value):
        bad = [v for v in value if not math.isfinite(v)]
        return f"must be finite, not {bad[0]}" if bad else None
    return f"must be a number, boolean, string or list of numbers, not {value!r}"


def parse_grid(text: str, scenario: Scenario, file: str = "<grid>") -> list[ParameterSet]:
    """Parse a grid file into parameter sets.

    Parameters
    ----------
    text : str
        YAML text of the grid file.
    scenario : Scenario
        The scenario the parameters belong to (component names are checked).
    file : str
        Name of the grid file, for messages.

    Returns
    -------
    list of ParameterSet
        One per run, in order: the listed runs outermost, the grid keys in
        the file's order (the last one varies fastest).

    Raises
    ------
    ScenarioError
        Listing every problem, each with the grid file and line.
    """
    problems: list[Problem] = []
    data, lines, duplicates = compose_yaml(text, file)
    problems.extend(duplicates)

    def err(path, message):
        while path and path not in lines:
            path = path[:-1]
        problems.append(Problem(message, file, lines.get(path)))

    if not isinstance(data, dict):
        raise ScenarioError(Problem("a grid file is a mapping with 'grid', 'runs' and/or 'fixed'", file, 1))
    for key in data:
        if key not in ("grid", "runs", "fixed"):
            err((key,), f"unknown key '{key}' (allowed: fixed, grid, runs)")
    if "grid" not in data and "runs" not in data:
        err((), "the grid file needs 'grid' (values to combine) or 'runs' (a list of parameter sets)")

    owner: dict[str, str] = {}

    def check_key(key, path, where: str) -> bool:
        if not isinstance(key, str) or "." not in key:
            err(path, f"{where}: '{key}' is not 'component.parameter' or 'experiment.<key>'")
            return False
        head, _, rest = key.partition(".")
        if head == "experiment":
            if rest not in EXPERIMENT_KEYS:
                err(path, f"{where}: unknown experiment key '{rest}' (allowed: {', '.join(EXPERIMENT_KEYS)})")
                return False
        elif head not in scenario.components:
            close = difflib.get_close_matches(head, list(scenario.components), n=3, cutoff=0.6)
            hint = f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""
            err(path, f"{where}: unknown component '{head}'{hint}")
            return False
        first = owner.setdefault(key, where.split(" ")[0])
        if first != where.split(" ")[0]:
            err(path, f"{where}: '{key}' is also set in '{first}'; give each key one place")
            return False
        return True

    def check_value(key, value, path, where) -> bool:
        problem = _value_problem(value)
        if problem:
            err(path, f"{where}: '{key}' {problem}")
        return problem is None

    fixed: list[tuple[str, Any]] = []
    raw = data.get("fixed") or {}
    if not isinstance(raw, dict):
        err(("fixed",), "fixed must be a mapping of 'component.parameter: value'")
        raw = {}
    for key, value in raw.items():
        if check_key(key, ("fixed", key), "fixed") and check_value(key, value, ("fixed", key), "fixed"):
            fixed.append((key, value))

    axes: list[tuple[str, list]] = []
    raw = data.get("grid") or {}
    if not isinstance(raw, dict):
        err(("grid",), "grid must be a mapping of 'component.parameter: [values]'")
        raw = {}
    for key, values in raw.items():
        path = ("grid", key)
        if not check_key(key, path, "grid"):
            continue
        if not isinstance(values, list) or not values:
            err(path, f"grid: '{key}' needs a non-empty list of values, not {values!r}")
            continue
        if all(check_value(key, v, path + (i,), "grid") for i, v in enumerate(values)):
            axes.append((key, values))

    listed: list[list[tuple[str, Any]]] = []
    raw = data.get("runs")
    if raw is not None:
        if not isinstance(raw, list) or not raw:
            err(("runs",), "runs must be a non-empty list of {component.parameter: value} mappings")
            raw = []
        for i, item in enumerate(raw):
            path = ("runs", i)
            if not isinstance(item, dict) or not item:
                err(path, f"runs: item {i + 1} must be a non-empty mapping, not {item!r}")
                continue
            ok, entry = True, []
            for key, value in item.items():
                ok &= check_key(key, path + (key,), f"runs (item {i + 1})") and \
                    check_value(key, value, path + (key,), f"runs (item {i + 1})")
                entry.append((key, value))
            if ok:
                listed.append(entry)

    total = (len(listed) or 1) * math.prod(len(v) for _, v in axes) if (axes or listed) else 0
    if total > _MAX_RUNS:
        err((), f"the grid has {total} runs; at most {_MAX_RUNS} are allowed")
    if problems:
        raise ScenarioError(problems)
    sets: list[ParameterSet] = []
    for entry in listed or [[]]:
        for point in itertools.product(*[[(k, v) for v in values] for k, values in axes]):
            sets.append(tuple(fixed) + tuple(entry) + tuple(point))
    return sets


def load_grid(path: str | Path, scenario: Scenario) -> list[ParameterSet]:
    """Read a grid file; see :func:`parse_grid`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(Problem("no such grid file", str(path))) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(Problem(f"cannot read the grid file: {exc}", str(path))) from None
    return parse_grid(text, scenario, str(path))


# -- one run ---------------------------------------------------------------------------

def scenario_with(path: str | Path, parameters: Iterable[tuple[str, Any]]) -> Scenario:
    """The scenario file with parameters and experiment keys replaced.

    The values are written into the scenario's YAML data, which is then
    parsed again, so that every check of a scenario (steps on the grid,
    events inside the experiment, finite numbers) applies to the result.

    Raises
    ------
    ScenarioError
        If the changed scenario is not valid.
    """
    path = Path(path).resolve()
    base = load_scenario(path)  # the file itself must be valid
    if path.suffix.lower() in (".ssp", ".ssd"):
        raise ScenarioError(Problem("sweeps and tuning change a YAML scenario; write this SSP system as a "
                                    "YAML scenario to vary its parameters", str(path)))
    data = compose_yaml(path.read_text(encoding="utf-8"), str(path))[0]
    for key, value in parameters:
        head, _, rest = key.partition(".")
        if head == "experiment":
            data.setdefault("experiment", {})
            data["experiment"][rest] = value
        else:
            if head not in base.components:
                raise ScenarioError(Problem(f"'{key}': unknown component '{head}'", str(path)))
            comp = data["components"][head]
            if comp.get("parameters") is None:
                comp["parameters"] = {}
            comp["parameters"][rest] = value
    return parse_scenario(yaml.safe_dump(data, sort_keys=False), path)


@dataclass(frozen=True)
class RunTask:
    """One run of a sweep, as sent to a worker (plain data, picklable).

    Attributes
    ----------
    index : int
        Position in the sweep, 0-based.
    scenario : str
        Absolute path of the scenario file.
    parameters : ParameterSet
        Values that replace the scenario's.
    out : str
        Result folder of the run.
    plots : bool
        Also draw the plots.
    """

    index: int
    scenario: str
    parameters: ParameterSet
    out: str
    plots: bool = False


def _flat_metrics(metrics: dict, prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for k, v in metrics.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            flat.update(_flat_metrics(v, name + "."))
        elif isinstance(v, (bool, int, float, str)) or v is None:
            flat[name] = v
    return flat


def run_task(task: RunTask) -> dict:
    """Run one parameter set into its folder; never raises for a failing run.

    Returns
    -------
    dict
        A row of ``sweep.csv``: ``status``, ``steps``, ``end_time``,
        ``wall_time_s``, ``error`` and ``metrics`` (flattened dict).
    """
    from .execution import run
    from .system import build_system

    row = {"status": "failed", "steps": 0, "end_time": None, "wall_time_s": None, "error": "", "metrics": {},
           "worker": worker_name()}
    with unpinned():
        try:
            system = build_system(scenario_with(task.scenario, task.parameters))
            s = run(system, task.out, plots=task.plots).summary
            row.update(status=s.status, steps=s.steps, end_time=s.end_time, wall_time_s=s.wall_time_s,
                       error=(s.error or {}).get("message", "") or (s.report_error or ""),
                       metrics=_flat_metrics(s.metrics or {}))
        except CosimError as exc:
            row.update(status="invalid", error=str(exc).replace("\n", "; "))
        except Exception as exc:  # a bug must cost one run, not the sweep
            row.update(error=f"{type(exc).__name__}: {exc}")
    return row


def worker_name() -> str:
    """``host:pid`` of the process doing a run."""
    return f"{os.uname().nodename}:{os.getpid()}"


@contextmanager
def unpinned():
    """Isolated components of parallel runs must not pile their workers onto one CPU."""
    previous = os.environ.get("COSIM_ISOLATION_PIN")
    os.environ["COSIM_ISOLATION_PIN"] = "0"
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop("COSIM_ISOLATION_PIN", None)
        else:
            os.environ["COSIM_ISOLATION_PIN"] = previous


# -- executors ----------------------------------------------------------------------------

class LocalExecutor:
    """Runs tasks in a pool of processes on this machine.

    Parameters
    ----------
    workers : int, optional
        Number of processes (default: the CPUs this process may use).

    Notes
    -----
    The pool starts with the first task and lives until :meth:`close`, so
    that a search evaluating one generation after another pays the start of
    its processes once.  At most ``workers`` tasks are in flight.  When a
    worker process dies the pool breaks and every task in flight is a
    suspect: each is run again alone, in a fresh process; a task that kills
    that one too is reported as failed.
    """

    def __init__(self, workers: int | None = None):
        self.workers = max(1, workers or len(os.sched_getaffinity(0)))
        self._pool: ProcessPoolExecutor | None = None

    @staticmethod
    def _new_pool(n: int) -> ProcessPoolExecutor:
        import multiprocessing

        # spawn: a fresh interpreter per worker, nothing inherited from a parent
        # that may have loaded FMU binaries or started threads
        return ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"))

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = self._new_pool(self.workers)
        return self._pool

    def _drop_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, bool, Any]]:
        """Yield ``(index, ok, result)`` as tasks finish; ``result`` is a message when not ok."""
        queue = deque(range(len(items)))
        inflight: dict = {}
        try:
            while queue or inflight:
                pool = self._get_pool()
                while queue and len(inflight) < self.workers:
                    i = queue.popleft()
                    inflight[pool.submit(fn, items[i])] = i
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                suspects = []
                for fut in done:
                    i = inflight.pop(fut)
                    try:
                        yield i, True, fut.result()
                    except BrokenProcessPool:
                        suspects.append(i)
                    except Exception as exc:
                        yield i, False, f"{type(exc).__name__}: {exc}"
                if not suspects:
                    continue
                wait(inflight)  # they all end once the pool is broken
                for fut in list(inflight):
                    i = inflight.pop(fut)
                    if fut.exception() is None:
                        yield i, True, fut.result()
                    else:
                        suspects.append(i)
                self._drop_pool()
                for i in sorted(suspects):
                    yield (i, *self._alone(fn, items[i]))
        except BaseException:
            self._drop_pool()  # tasks still in flight must not outlive an interrupted map
            raise

    def _alone(self, fn: Callable, item) -> tuple[bool, Any]:
        pool = self._new_pool(1)
        try:
            return True, pool.submit(fn, item).result()
        except BrokenProcessPool:
            return False, ("the run's process died (a crash in an FMU? run that component with "
                           "'isolate: true' to find out which)")
        except Exception as exc:
            return False, f"{type(exc).__name__}: {exc}"
        finally:
            pool.shutdown(wait=True)

    def close(self) -> None:
        """End the worker processes."""
        self._drop_pool()

    def __enter__(self) -> "LocalExecutor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"local pool of {self.workers} processes"


class DaskExecutor:
    """Runs tasks on a Dask distributed cluster.

    Parameters
    ----------
    address : str or distributed.Client
        Scheduler address (``tcp://host:8786``) or a connected client.
    timeout : float
        How long to wait for the scheduler, s.

    Raises
    ------
    CosimError
        If Dask is not installed or the scheduler cannot be reached (a user error).
    """

    def __init__(self, address, timeout: float = 10.0):
        try:
            from distributed import Client
        except ImportError:
            raise CosimError("--scheduler needs Dask: pip install 'cosim[distributed]'") from None
        if isinstance(address, Client):
            self.client, self._own = address, False
        else:
            try:
                self.client, self._own = Client(address, timeout=timeout), True
            except (OSError, TimeoutError, ValueError, TypeError) as exc:
                raise CosimError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self.address = self.client.scheduler.address

    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, bool, Any]]:
        """Yield ``(index, ok, result)`` as tasks finish; ``result`` is a message when not ok."""
        from distributed import as_completed

        futures = {self.client.submit(fn, item, pure=False): i for i, item in enumerate(items)}
        try:
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    yield i, True, fut.result()
                except Exception as exc:  # KilledWorker, a lost connection, ...
                    yield i, False, f"{type(exc).__name__}: {exc}"
        finally:
            for fut in futures:
                fut.release()

    def close(self) -> None:
        """Disconnect (a client passed in stays open)."""
        if self._own:
            self.client.close()

    def __enter__(self) -> "DaskExecutor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Dask scheduler {self.address}"


def make_executor(workers: int | None = None, scheduler: str | None = None):
    """A :class:`DaskExecutor` for a scheduler address, else a :class:`LocalExecutor`."""
    if scheduler:
        return DaskExecutor(scheduler)
    return LocalExecutor(workers)


# -- the sweep ------------------------------------------------------------------------------

@dataclass
class SweepResult:
    """What a sweep did: one row per run, in run order."""

    out: Path
    rows: list[dict] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def counts(self) -> dict[str, int]:
        """Number of runs per status."""
        counts: dict[str, int] = {}
        for r in self.rows:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        return counts

    @property
    def ok(self) -> bool:
        return all(r["status"] in ("completed", "terminated") for r in self.rows)


_FIXED_COLUMNS = ("status", "steps", "end_time", "wall_time_s", "worker", "error")


def _write_table(path: Path, rows: list[dict], keys: list[str]) -> None:
    metric_keys: list[str] = []
    for r in rows:
        for k in r.get("metrics", {}):
            if k not in metric_keys:
                metric_keys.append(k)
    taken = {"run", "folder", *keys, *_FIXED_COLUMNS}
    metric_cols = [(k if k not in taken else f"metrics.{k}", k) for k in metric_keys]
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "folder", *keys, *_FIXED_COLUMNS, *[c for c, _ in metric_cols]])
        for r in rows:
            params = dict(r["parameters"])
            w.writerow([r["run"], r["folder"],
                        *[json.dumps(params[k]) if isinstance(params.get(k), list) else params.get(k, "")
                          for k in keys],
                        *["" if r.get(c) is None else r.get(c) for c in _FIXED_COLUMNS],
                        *["" if r["metrics"].get(k) is None else r["metrics"].get(k) for _, k in metric_cols]])
    tmp.replace(path)


def _summary_of_lost_run(folder: Path, scenario_path, message: str) -> None:
    """A run whose process died wrote no summary.json; say what is known."""
    from .results import write_summary

    if not (folder / "summary.json").exists():
        folder.mkdir(parents=True, exist_ok=True)
        write_summary(folder / "summary.json", {"scenario": str(scenario_path), "status": "failed",
                                                "error": {"message": message}})


def plan(scenario_path: str | Path, sets: Sequence[ParameterSet], out: str | Path,
         plots: bool = False) -> list[RunTask]:
    """Validate every parameter set and lay out one task per run.

    Raises
    ------
    ScenarioError
        Naming each run whose parameters do not fit the scenario or its FMUs.
    """
    from .system import build_system

    scenario_path = str(Path(scenario_path).resolve())
    out = Path(out).resolve()
    width = max(4, len(str(len(sets))))
    problems: list[Problem] = []
    tasks = []
    for i, params in enumerate(sets):
        label = ", ".join(f"{k}={json.dumps(v)}" for k, v in params)
        try:
            build_system(scenario_with(scenario_path, params))
        except ScenarioError as exc:
            problems.extend(Problem(f"run {i + 1} ({label}): {p.message}", p.file, None) for p in exc.problems)
        tasks.append(RunTask(i, scenario_path, params, str(out / f"run-{i + 1:0{width}d}"), plots))
    if problems:
        shown = problems[:20]
        if len(problems) > 20:
            shown.append(Problem(f"... and {len(problems) - 20} more problems", problems[0].file))
        raise ScenarioError(shown)
    return tasks


def sweep(scenario_path: str | Path, sets: Sequence[ParameterSet], out: str | Path, executor=None,
          plots: bool = False, progress: Callable[[int, int, dict], None] | None = None) -> SweepResult:
    """Run a scenario once per parameter set and tabulate the runs.

    Parameters
    ----------
    scenario_path : str or Path
        The scenario file.
    sets : sequence of ParameterSet
        Parameter sets, e.g. from :func:`load_grid`.
    out : str or Path
        Folder for ``run-NNNN/`` folders, ``sweep.json`` (the plan) and
        ``sweep.csv`` (rewritten as runs finish, so it survives an interrupt).
    executor : LocalExecutor or DaskExecutor, optional
        Where the runs go (default: a local pool of one process per core).
    plots : bool
        Also draw each run's plots.
    progress : callable, optional
        ``progress(done, total, row)`` after each run.

    Returns
    -------
    SweepResult

    Raises
    ------
    ScenarioError
        If a parameter set does not fit (nothing is run then).
    """
    t0 = _time.perf_counter()
    out = Path(out)
    tasks = plan(scenario_path, sets, out, plots)
    out.mkdir(parents=True, exist_ok=True)
    keys: list[str] = []
    for params in sets:
        for k, _ in params:
            if k not in keys:
                keys.append(k)
    (out / "sweep.json").write_text(json.dumps({
        "scenario": str(Path(scenario_path).resolve()),
        "runs": [{"run": t.index + 1, "folder": Path(t.out).name, "parameters": dict(t.parameters)} for t in tasks],
    }, indent=2) + "\n")
    executor = executor or LocalExecutor()
    result = SweepResult(out)
    rows: list[dict | None] = [None] * len(tasks)
    done = 0
    for i, ok, value in executor.map_unordered(run_task, tasks):
        task = tasks[i]
        row = value if ok else {"status": "failed", "steps": 0, "end_time": None, "wall_time_s": None,
                                "worker": "", "error": value, "metrics": {}}
        row.update(run=i + 1, folder=Path(task.out).name, parameters=task.parameters)
        if not ok:
            _summary_of_lost_run(Path(task.out), scenario_path, value)
        rows[i] = row
        done += 1
        _write_table(out / "sweep.csv", [r for r in rows if r is not None], keys)
        if progress is not None:
            progress(done, len(tasks), row)
    result.rows = [r for r in rows if r is not None]
    result.wall_time_s = _time.perf_counter() - t0
    return result


def progress_bar(total: int, quiet: bool = False):
    """A tqdm bar of finished runs on a terminal (``None`` otherwise) and its closer."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="run", leave=False, dynamic_ncols=True, file=sys.stderr)
    counts: dict[str, int] = {}

    def update(done: int, total: int, row: dict) -> None:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
        bar.set_postfix(counts, refresh=False)
        bar.update(done - bar.n)

    return update, bar.close


def command(args) -> int:
    """``cosim sweep``: exit code 0 when every run completed, 1 when one failed."""
    scenario = load_scenario(args.scenario)
    sets = load_grid(args.grid, scenario)
    out = Path(args.out) if args.out else Path("results") / f"{scenario.name}-sweep"
    if args.workers is not None and args.workers < 1:
        raise ScenarioError(f"--workers {args.workers}: at least one worker is needed", scenario.file)
    executor = make_executor(args.workers, args.scheduler)
    update, close = progress_bar(len(sets), args.quiet)
    try:
        result = sweep(scenario.path, sets, out, executor, plots=args.plots, progress=update)
    finally:
        close()
        executor.close()
    counts = ", ".join(f"{n} {status}" for status, n in result.counts.items())
    if not args.quiet:
        print(f"{scenario.name}: {len(result.rows)} runs on {executor!r} in {result.wall_time_s:.1f} s: "
              f"{counts}; table in {out / 'sweep.csv'}")
    failed = [r for r in result.rows if r["status"] not in ("completed", "terminated")]
    for r in failed[:10]:
        label = ", ".join(f"{k}={json.dumps(v)}" for k, v in r["parameters"])
        print(f"cosim: run {r['run']} ({label}) {r['status']}: {r['error']}", file=sys.stderr)
    if len(failed) > 10:
        print(f"cosim: ... and {len(failed) - 10} more failed runs (see {out / 'sweep.csv'})", file=sys.stderr)
    return 1 if failed else 0
