"""Tuning parameters (controller gains) against signal constraints.

``cosim tune SCENARIO --spec TUNE.yaml`` searches the parameters named in the
spec for values whose run keeps recorded signals inside bounds over time
windows, the way Simulink's Signal Constraint block (Response Optimization)
states a design goal: the step response of a balance error, say, must settle
into a band after some time and never overshoot a limit.

The spec file
-------------
.. code-block:: yaml

    parameters:                      # what is tuned, with its bounds
      ctrl.kp: {min: 0.0, max: 20.0, start: 1.0}
      ctrl.ki: {min: 0.0, max: 20.0}
    constraints:                     # bounds on recorded signals
      - {signal: err.y, abs: 0.02, from: 1.0}          # |err| <= 0.02 for t >= 1 s
      - {signal: plant.y, upper: 1.05}                 # over the whole run
      - {signal: plant.y, lower: [[0.5, 0.0], [1.0, 0.9]], from: 0.5}  # piecewise linear in t
    objective:                       # optional: what to minimise as well
      - {signal: err.y, measure: iae, weight: 1.0}     # iae | ise | itae | max_abs | final
    fixed: {experiment.stop: 2.0}    # set in every run (like a grid file's 'fixed')
    method: differential-evolution   # or nelder-mead
    seed: 1
    max_evaluations: 200
    population: 12                   # candidates per generation (differential evolution)

Cost of a candidate
-------------------
For each constraint, the worst excursion beyond its bound inside its window
(in the signal's unit) times its ``weight``; plus, for each objective, its
measure times its weight.  Without an objective the search is a feasibility
problem, as in Simulink: it stops at the first candidate that meets every
constraint (cost 0).  A run that fails costs ``1e6`` plus ``1e6`` times the
fraction of the run it did not reach, so the search is still drawn towards
runs that last longer.

Every candidate is a run through the executors of :mod:`cosim.sweep` (a
local process pool, or Dask): differential evolution evaluates each
generation in parallel; Nelder-Mead is sequential by nature.  With the same
seed the search visits the same candidates in the same order, whatever the
executor.  The result folder receives ``tune.json`` (best parameters, their
cost and constraint violations, the search's settings), ``history.csv``
(every evaluation in order), ``best.yaml`` (the best parameters as a grid
file for ``cosim sweep``) and ``best/`` (a full run with them).
"""

from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from .errors import CosimError, Problem, ScenarioError
from .scenario import Scenario, compose_yaml, load_scenario
from .sweep import (EXPERIMENT_KEYS, ParameterSet, _value_problem, make_executor, scenario_with,
                    unpinned, worker_name)

__all__ = ["TunedParameter", "SignalConstraint", "Objective", "TuneSpec", "TuneResult", "load_spec",
           "parse_spec", "violation", "measure", "tune", "METHODS", "MEASURES", "FAILED_COST"]

METHODS = ("differential-evolution", "nelder-mead")
MEASURES = ("iae", "ise", "itae", "max_abs", "final")
#: Cost of a failed run (plus as much again times the fraction of the run not reached).
FAILED_COST = 1e6


@dataclass(frozen=True)
class TunedParameter:
    """A tuned ``component.parameter`` with its bounds and start value."""

    key: str
    lower: float
    upper: float
    start: float


@dataclass(frozen=True)
class SignalConstraint:
    """Bounds on a recorded signal over a time window.

    Attributes
    ----------
    signal : str
        ``component.variable``.
    upper, lower : tuple of (t, value) points, optional
        Piecewise-linear bound in time (a constant is one point); held
        beyond its first and last points.  Unit of the signal.
    start, stop : float
        Window, s (``stop = inf``: to the end of the run).
    weight : float
        Factor of this constraint's violation in the cost.
    """

    signal: str
    upper: tuple[tuple[float, float], ...] | None = None
    lower: tuple[tuple[float, float], ...] | None = None
    start: float = -math.inf
    stop: float = math.inf
    weight: float = 1.0
    text: str = ""


@dataclass(frozen=True)
class Objective:
    """A measure of a signal's error from a target, minimised with the constraints."""

    signal: str
    measure: str = "iae"
    target: float = 0.0
    start: float = -math.inf
    stop: float = math.inf
    weight: float = 1.0


@dataclass(frozen=True)
class TuneSpec:
    """A parsed tuning spec."""

    parameters: tuple[TunedParameter, ...]
    constraints: tuple[SignalConstraint, ...]
    objectives: tuple[Objective, ...] = ()
    fixed: ParameterSet = ()
    method: str = "differential-evolution"
    seed: int = 0
    max_evaluations: int = 200
    population: int | None = None
    tolerance: float = 1e-6

    @property
    def signals(self) -> tuple[str, ...]:
        """The recorded signals that the cost needs."""
        seen: list[str] = []
        for item in (*self.constraints, *self.objectives):
            if item.signal not in seen:
                seen.append(item.signal)
        return tuple(seen)


# -- the cost of one run ------------------------------------------------------------------

def _bound(points: tuple[tuple[float, float], ...], t: np.ndarray) -> np.ndarray:
    if len(points) == 1:
        return np.full_like(t, points[0][1])
    times, values = zip(*points)
    return np.interp(t, times, values)


def violation(time: np.ndarray, values: np.ndarray, c: SignalConstraint) -> float:
    """Worst excursion of a signal beyond a constraint's bounds inside its window.

    Parameters
    ----------
    time : ndarray
        Sample times, s.
    values : ndarray
        The signal at those times.
    c : SignalConstraint
        The constraint.

    Returns
    -------
    float
        ``max(0, x - upper, lower - x)`` over the window, in the signal's
        unit; 0 when no sample lies in the window.  NaN samples count as
        infinitely far out.
    """
    inside = (time >= c.start - 1e-12) & (time <= c.stop + 1e-12)
    if not inside.any():
        return 0.0
    t, x = time[inside], values[inside]
    worst = np.zeros_like(x)
    if c.upper is not None:
        worst = np.maximum(worst, x - _bound(c.upper, t))
    if c.lower is not None:
        worst = np.maximum(worst, _bound(c.lower, t) - x)
    worst = np.where(np.isnan(x), np.inf, worst)
    return float(worst.max())


def measure(time: np.ndarray, values: np.ndarray, o: Objective) -> float:
    """An objective's measure of ``values - target`` over its window.

    ``iae`` = integral of |e| dt, ``ise`` = integral of e^2 dt, ``itae`` =
    integral of t |e| dt (trapezoidal, in signal unit times s), ``max_abs`` =
    max |e|, ``final`` = |e| at the last sample in the window.
    """
    inside = (time >= o.start - 1e-12) & (time <= o.stop + 1e-12)
    if not inside.any():
        return 0.0
    t, e = time[inside], values[inside] - o.target
    if o.measure == "max_abs":
        return float(np.max(np.abs(e)))
    if o.measure == "final":
        return float(abs(e[-1]))
    f = {"iae": np.abs(e), "ise": e * e, "itae": t * np.abs(e)}[o.measure]
    return float(np.sum((f[1:] + f[:-1]) * np.diff(t)) / 2.0) if len(t) > 1 else 0.0


@dataclass(frozen=True)
class Candidate:
    """One evaluation, as sent to a worker (plain data, picklable)."""

    index: int
    scenario: str
    parameters: ParameterSet
    spec: TuneSpec


def _scenario_for(scenario_path: str, parameters: ParameterSet, spec: TuneSpec) -> Scenario:
    """The scenario with the candidate's values, recording only what the cost needs."""
    s = scenario_with(scenario_path, parameters)
    return replace(s, results=replace(s.results, outputs=tuple((sig, None) for sig in spec.signals),
                                      report=None, mat=False))


def evaluate_candidate(c: Candidate) -> dict:
    """Run one candidate in memory and compute its cost; never raises for a failing run.

    Returns
    -------
    dict
        ``cost``, ``violations`` and ``objectives`` (lists, in spec order),
        ``status``, ``end_time``, ``error``, ``worker``.
    """
    from .execution import simulate
    from .system import build_system

    spec = c.spec
    row: dict[str, Any] = {"cost": 2 * FAILED_COST, "violations": [], "objectives": [], "status": "failed",
                           "end_time": None, "error": "", "worker": worker_name()}
    with unpinned():
        try:
            scenario = _scenario_for(c.scenario, c.parameters, spec)
            res = simulate(build_system(scenario))
        except CosimError as exc:
            row.update(status="invalid", error=str(exc).replace("\n", "; "))
            return row
        except Exception as exc:  # a bug must cost one evaluation, not the search
            row.update(error=f"{type(exc).__name__}: {exc}")
            return row
    s, r = res.summary, res.results
    viol = [violation(r.time, r[con.signal], con) for con in spec.constraints]
    objs = [measure(r.time, r[o.signal], o) for o in spec.objectives]
    cost = sum(con.weight * v for con, v in zip(spec.constraints, viol)) + \
        sum(o.weight * m for o, m in zip(spec.objectives, objs))
    if not res.ok:
        exp = scenario.experiment
        missing = (exp.stop - s.end_time) / (exp.stop - exp.start)
        finite = cost if math.isfinite(cost) else 0.0
        cost = FAILED_COST * (1.0 + missing) + min(finite, FAILED_COST / 10)
    elif not math.isfinite(cost):
        cost = FAILED_COST
    row.update(cost=float(cost), violations=viol, objectives=objs, status=s.status, end_time=s.end_time,
               error=(s.error or {}).get("message", ""))
    return row


# -- spec files -------------------------------------------------------------------------------

def _points(value, what: str) -> tuple[tuple[float, float], ...] | str:
    """A bound as (t, value) points, or a message saying what is wrong."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return ((0.0, float(value)),) if math.isfinite(value) else f"{what} must be finite, not {value}"
    if isinstance(value, list) and value and all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                        and math.isfinite(x) for x in p) for p in value):
        times = [float(p[0]) for p in value]
        if any(b <= a for a, b in zip(times, times[1:])):
            return f"{what}: the times of its points must increase"
        return tuple((float(a), float(b)) for a, b in value)
    return f"{what} must be a number or a list of [time, value] points, not {value!r}"


def parse_spec(text: str, scenario: Scenario, file: str = "<tune spec>") -> TuneSpec:
    """Parse a tuning spec; every problem is reported at once, with its line.

    Raises
    ------
    ScenarioError
        If the spec is malformed or names unknown components.
    """
    problems: list[Problem] = []
    data, lines, duplicates = compose_yaml(text, file)
    problems.extend(duplicates)

    def err(path, message):
        while path and path not in lines:
            path = path[:-1]
        problems.append(Problem(message, file, lines.get(path)))

    if not isinstance(data, dict):
        raise ScenarioError(Problem("a tuning spec is a mapping with 'parameters' and 'constraints'", file, 1))
    allowed = {"parameters", "constraints", "objective", "fixed", "method", "seed", "max_evaluations",
               "population", "tolerance"}
    for key in data:
        if key not in allowed:
            err((key,), f"unknown key '{key}' (allowed: {', '.join(sorted(allowed))})")

    def number(value, path, what, positive=False, integer=False):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
            err(path, f"{what} must be {'an integer' if integer else 'a number'}, not {value!r}")
            return None
        if not math.isfinite(value):
            err(path, f"{what} must be finite, not {value}")
            return None
        if positive and value <= 0:
            err(path, f"{what} must be positive, not {value}")
            return None
        return value

    def component_key(key, path, where) -> bool:
        if not isinstance(key, str) or "." not in key:
            err(path, f"{where}: '{key}' is not 'component.parameter'")
            return False
        head = key.partition(".")[0]
        if head == "experiment":
            if where == "parameters":
                err(path, f"{where}: '{key}': experiment keys cannot be tuned")
                return False
            if key.partition(".")[2] not in EXPERIMENT_KEYS:
                err(path, f"{where}: unknown experiment key '{key}'")
                return False
        elif head not in scenario.components:
            err(path, f"{where}: unknown component '{head}'")
            return False
        return True

    params: list[TunedParameter] = []
    raw = data.get("parameters")
    if not isinstance(raw, dict) or not raw:
        err(("parameters",), "parameters must be a mapping of 'component.parameter: {min, max[, start]}'")
        raw = {}
    for key, b in raw.items():
        path = ("parameters", key)
        if not component_key(key, path, "parameters"):
            continue
        if not isinstance(b, dict) or not {"min", "max"} <= set(b) or set(b) - {"min", "max", "start"}:
            err(path, f"parameters: '{key}' needs {{min: ..., max: ...}} and optionally start, not {b!r}")
            continue
        lo = number(b["min"], path + ("min",), f"parameters: '{key}' min")
        hi = number(b["max"], path + ("max",), f"parameters: '{key}' max")
        if lo is None or hi is None:
            continue
        if hi <= lo:
            err(path, f"parameters: '{key}': max ({hi:g}) must be above min ({lo:g})")
            continue
        start = number(b.get("start", (lo + hi) / 2), path + ("start",), f"parameters: '{key}' start")
        if start is None:
            continue
        if not lo <= start <= hi:
            err(path + ("start",), f"parameters: '{key}': start {start:g} is outside [{lo:g}, {hi:g}]")
            continue
        params.append(TunedParameter(key, float(lo), float(hi), float(start)))

    def window(item, path, what):
        start = number(item["from"], path + ("from",), f"{what} from") if "from" in item else -math.inf
        stop = number(item["to"], path + ("to",), f"{what} to") if "to" in item else math.inf
        if start is not None and stop is not None and stop <= start:
            err(path, f"{what}: 'to' ({stop:g}) must be after 'from' ({start:g})")
        return start, stop

    def signal(item, path, what):
        sig = item.get("signal")
        if not isinstance(sig, str) or "." not in sig:
            err(path, f"{what}: 'signal' must be 'component.variable', not {sig!r}")
            return None
        if sig.partition(".")[0] not in scenario.components:
            err(path, f"{what}: unknown component '{sig.partition('.')[0]}'")
            return None
        return sig

    constraints: list[SignalConstraint] = []
    raw = data.get("constraints")
    if raw is None:
        raw = []
        if not data.get("objective"):
            err((), "the spec needs 'constraints' (signal bounds) or an 'objective'")
    if not isinstance(raw, list):
        err(("constraints",), "constraints must be a list of {signal, upper/lower/abs, from, to}")
        raw = []
    for i, item in enumerate(raw):
        path, what = ("constraints", i), f"constraint {i + 1}"
        if not isinstance(item, dict):
            err(path, f"{what} must be a mapping, not {item!r}")
            continue
        extra = set(item) - {"signal", "upper", "lower", "abs", "from", "to", "weight"}
        if extra:
            err(path, f"{what}: unknown key(s) {', '.join(sorted(map(str, extra)))}")
            continue
        sig = signal(item, path, what)
        if "abs" in item and ("upper" in item or "lower" in item):
            err(path, f"{what}: give 'abs' or 'upper'/'lower', not both")
            continue
        bounds = {}
        if "abs" in item:
            a = number(item["abs"], path + ("abs",), f"{what} abs", positive=True)
            if a is not None:
                bounds = {"upper": ((0.0, float(a)),), "lower": ((0.0, -float(a)),)}
        for side in ("upper", "lower"):
            if side in item:
                pts = _points(item[side], f"{what} {side}")
                if isinstance(pts, str):
                    err(path + (side,), pts)
                else:
                    bounds[side] = pts
        if not bounds and "abs" not in item:
            err(path, f"{what}: needs 'upper', 'lower' or 'abs'")
            continue
        start, stop = window(item, path, what)
        weight = number(item.get("weight", 1.0), path + ("weight",), f"{what} weight", positive=True)
        if None in (sig, start, stop, weight) or not bounds:
            continue
        constraints.append(SignalConstraint(sig, bounds.get("upper"), bounds.get("lower"), start, stop,
                                            float(weight), json.dumps(item, default=str)))

    objectives: list[Objective] = []
    raw = data.get("objective") or []
    if isinstance(raw, dict):
        raw = [raw]
    if not isinstance(raw, list):
        err(("objective",), "objective must be a mapping {signal, measure, ...} or a list of them")
        raw = []
    for i, item in enumerate(raw):
        path, what = ("objective",) + ((i,) if isinstance(data.get("objective"), list) else ()), f"objective {i + 1}"
        if not isinstance(item, dict):
            err(path, f"{what} must be a mapping, not {item!r}")
            continue
        extra = set(item) - {"signal", "measure", "target", "from", "to", "weight"}
        if extra:
            err(path, f"{what}: unknown key(s) {', '.join(sorted(map(str, extra)))}")
            continue
        sig = signal(item, path, what)
        m = item.get("measure", "iae")
        if m not in MEASURES:
            err(path + ("measure",), f"{what}: measure must be one of {', '.join(MEASURES)}, not {m!r}")
            continue
        target = number(item.get("target", 0.0), path + ("target",), f"{what} target")
        start, stop = window(item, path, what)
        weight = number(item.get("weight", 1.0), path + ("weight",), f"{what} weight", positive=True)
        if None not in (sig, target, start, stop, weight):
            objectives.append(Objective(sig, m, float(target), start, stop, float(weight)))

    fixed: list[tuple[str, Any]] = []
    raw = data.get("fixed") or {}
    if not isinstance(raw, dict):
        err(("fixed",), "fixed must be a mapping of 'component.parameter: value'")
        raw = {}
    for key, value in raw.items():
        path = ("fixed", key)
        if not component_key(key, path, "fixed"):
            continue
        if key in {p.key for p in params}:
            err(path, f"fixed: '{key}' is also tuned")
            continue
        problem = _value_problem(value)
        if problem:
            err(path, f"fixed: '{key}' {problem}")
            continue
        fixed.append((key, value))

    method = data.get("method", "differential-evolution")
    if method not in METHODS:
        err(("method",), f"method must be one of {', '.join(METHODS)}, not {method!r}")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        err(("seed",), f"seed must be a non-negative integer, not {seed!r}")
        seed = 0
    budget = number(data.get("max_evaluations", 200), ("max_evaluations",), "max_evaluations", positive=True,
                    integer=True)
    population = None
    if "population" in data:
        population = number(data["population"], ("population",), "population", positive=True, integer=True)
        if population is not None and population < 4:
            err(("population",), f"population must be at least 4, not {population}")
    tol = number(data.get("tolerance", 1e-6), ("tolerance",), "tolerance", positive=True)
    if problems:
        raise ScenarioError(problems)
    return TuneSpec(tuple(params), tuple(constraints), tuple(objectives), tuple(fixed), method, seed,
                    int(budget), population, float(tol))


def load_spec(path: str | Path, scenario: Scenario) -> TuneSpec:
    """Read a tuning spec file; see :func:`parse_spec`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(Problem("no such tuning spec", str(path))) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(Problem(f"cannot read the tuning spec: {exc}", str(path))) from None
    return parse_spec(text, scenario, str(path))


# -- the search ----------------------------------------------------------------------------------

@dataclass
class TuneResult:
    """What a search found."""

    best: dict[str, float]
    cost: float
    feasible: bool
    violations: list[float]
    objectives: list[float]
    evaluations: int
    history: list[dict] = field(default_factory=list)
    message: str = ""
    out: Path | None = None


class _Enough(Exception):
    """Ends the search: a feasible point without objective, or the evaluation budget."""


class _Evaluator:
    """Runs candidates through an executor, keeps the history, stops the search when due."""

    def __init__(self, scenario_path: str, spec: TuneSpec, executor, progress=None):
        self.scenario_path = scenario_path
        self.spec = spec
        self.executor = executor
        self.history: list[dict] = []
        self.costs: dict[tuple, float] = {}
        self.progress = progress
        self.stop_reason = ""

    def _params(self, x) -> ParameterSet:
        return tuple(self.spec.fixed) + tuple((p.key, float(v)) for p, v in zip(self.spec.parameters, x))

    def batch(self, xs: Sequence[np.ndarray]) -> None:
        """Evaluate the candidates not seen yet, in parallel, in a fixed order."""
        new = []
        for x in xs:
            key = tuple(float(v) for v in x)
            if key not in self.costs and key not in {k for k, _ in new}:
                new.append((key, x))
        if not new:
            return
        room = self.spec.max_evaluations - len(self.history)
        spent = len(new) >= room
        if room <= 0:
            self.stop_reason = f"the budget of {self.spec.max_evaluations} evaluations is spent"
            raise _Enough
        new = new[:room]
        base = len(self.history)
        tasks = [Candidate(base + j, self.scenario_path, self._params(x), self.spec) for j, (_, x) in enumerate(new)]
        rows: list[dict | None] = [None] * len(tasks)
        for i, ok, value in self.executor.map_unordered(evaluate_candidate, tasks):
            rows[i] = value if ok else {"cost": 2 * FAILED_COST, "violations": [], "objectives": [],
                                        "status": "failed", "end_time": None, "error": value, "worker": ""}
        for (key, _), task, row in zip(new, tasks, rows):
            row.update(evaluation=task.index + 1, parameters={p.key: v for p, v in zip(self.spec.parameters, key)})
            self.history.append(row)
            self.costs[key] = row["cost"]
            if self.progress is not None:
                self.progress(len(self.history), self.spec.max_evaluations, min(self.costs.values()))
        if not self.spec.objectives and min(self.costs.values()) == 0.0:
            self.stop_reason = "every constraint is met"
            raise _Enough
        if spent:
            self.stop_reason = f"the budget of {self.spec.max_evaluations} evaluations is spent"
            raise _Enough

    def cost(self, x) -> float:
        key = tuple(float(v) for v in x)
        if key not in self.costs:
            self.batch([np.asarray(x)])
        return self.costs[key]

    def map(self, func, xs):
        """A map for scipy's ``workers``: evaluates the whole population at once."""
        xs = [np.asarray(x) for x in xs]
        self.batch(xs)
        return [func(x) for x in xs]


def tune(scenario_path: str | Path, spec: TuneSpec, out: str | Path | None = None, executor=None,
         plots: bool = False, progress=None) -> TuneResult:
    """Search the spec's parameters for the least cost.

    Parameters
    ----------
    scenario_path : str or Path
        The scenario file.
    spec : TuneSpec
        What to tune, against what (see :func:`parse_spec`).
    out : str or Path, optional
        Folder for ``tune.json``, ``history.csv``, ``best.yaml`` and the
        run ``best/``; nothing is written when ``None``.
    executor : LocalExecutor or DaskExecutor, optional
        Where the candidates run (default: a local pool, one process per core).
    plots : bool
        Draw the plots of the best run.
    progress : callable, optional
        ``progress(evaluations, budget, best_cost)``.

    Returns
    -------
    TuneResult

    Raises
    ------
    ScenarioError
        If the scenario does not accept the parameters or lacks the signals
        (checked before the search, at the start point).
    """
    from scipy.optimize import differential_evolution, minimize

    from .system import build_system

    scenario_path = str(Path(scenario_path).resolve())
    start = [p.start for p in spec.parameters]
    # checked once at the start point, so that a typo fails before the search
    build_system(_scenario_for(scenario_path, tuple(spec.fixed) + tuple(
        (p.key, p.start) for p in spec.parameters), spec))
    own = executor is None
    executor = executor or make_executor()
    ev = _Evaluator(scenario_path, spec, executor, progress)
    bounds = [(p.lower, p.upper) for p in spec.parameters]
    n = len(bounds)
    message = ""
    try:
        if spec.method == "differential-evolution":
            per_generation = spec.population or max(8, 4 * n)
            popsize = max(1, math.ceil(per_generation / n))
            generations = max(1, spec.max_evaluations // (popsize * n) - 1)
            import inspect

            seeding = {"rng": spec.seed} if "rng" in inspect.signature(differential_evolution).parameters \
                else {"seed": spec.seed}
            res = differential_evolution(ev.cost, bounds, popsize=popsize, maxiter=generations, tol=spec.tolerance,
                                         polish=False, updating="deferred", workers=ev.map, x0=start, **seeding)
        else:
            simplex = [start]
            for j, p in enumerate(spec.parameters):
                v = list(start)
                step = 0.1 * (p.upper - p.lower)
                v[j] = v[j] + step if v[j] + step <= p.upper else v[j] - step
                simplex.append(v)
            res = minimize(ev.cost, start, method="Nelder-Mead", bounds=bounds,
                           options={"maxfev": spec.max_evaluations, "initial_simplex": np.array(simplex),
                                    "xatol": spec.tolerance, "fatol": spec.tolerance})
        message = str(res.message)
    except _Enough:
        message = ev.stop_reason
    finally:
        if own:
            executor.close()
    if not ev.history:
        raise CosimError("the search evaluated no candidate")
    best_row = min(ev.history, key=lambda r: (r["cost"], r["evaluation"]))
    result = TuneResult(best=dict(best_row["parameters"]), cost=best_row["cost"],
                        feasible=best_row["status"] in ("completed", "terminated") and
                        all(v == 0.0 for v in best_row["violations"]),
                        violations=best_row["violations"], objectives=best_row["objectives"],
                        evaluations=len(ev.history), history=ev.history, message=message)
    if out is not None:
        result.out = Path(out)
        _write(result, spec, scenario_path, Path(out), plots)
    return result


def _write(result: TuneResult, spec: TuneSpec, scenario_path: str, out: Path, plots: bool) -> None:
    from .execution import run
    from .system import build_system

    out.mkdir(parents=True, exist_ok=True)
    keys = [p.key for p in spec.parameters]
    with open(out / "history.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["evaluation", *keys, "cost", "status", *[f"violation.{i + 1}" for i in range(len(spec.constraints))],
                    *[f"objective.{i + 1}" for i in range(len(spec.objectives))], "end_time", "worker", "error"])
        for r in result.history:
            viol = r["violations"] or [""] * len(spec.constraints)
            objs = r["objectives"] or [""] * len(spec.objectives)
            w.writerow([r["evaluation"], *[repr(r["parameters"][k]) for k in keys], repr(r["cost"]), r["status"],
                        *viol, *objs, r["end_time"], r["worker"], r["error"]])
    (out / "best.yaml").write_text(yaml.safe_dump({"runs": [{**dict(spec.fixed), **result.best}]}, sort_keys=False))
    best_run = run(build_system(scenario_with(scenario_path, tuple(spec.fixed) + tuple(result.best.items()))),
                   out / "best", plots=plots)
    (out / "tune.json").write_text(json.dumps({
        "scenario": scenario_path,
        "method": spec.method, "seed": spec.seed, "max_evaluations": spec.max_evaluations,
        "evaluations": result.evaluations, "stopped_because": result.message,
        "best": {"parameters": result.best, "cost": result.cost, "feasible": result.feasible,
                 "violations": [{"constraint": c.text, "violation": v}
                                for c, v in zip(spec.constraints, result.violations)],
                 "objectives": [{"signal": o.signal, "measure": o.measure, "value": v}
                                for o, v in zip(spec.objectives, result.objectives)],
                 "run": str(out / "best"), "run_status": best_run.summary.status},
        "parameters": [{"key": p.key, "min": p.lower, "max": p.upper, "start": p.start} for p in spec.parameters],
        "fixed": dict(spec.fixed),
    }, indent=2, default=str) + "\n")


def command(args) -> int:
    """``cosim tune``: exit code 0 when the best parameters meet every constraint, 1 when not."""
    scenario = load_scenario(args.scenario)
    spec = load_spec(args.spec, scenario)
    if args.seed is not None:
        spec = replace(spec, seed=args.seed)
    if args.max_evaluations is not None:
        if args.max_evaluations < 1:
            raise ScenarioError(f"--max-evaluations {args.max_evaluations}: at least one is needed", scenario.file)
        spec = replace(spec, max_evaluations=args.max_evaluations)
    if args.workers is not None and args.workers < 1:
        raise ScenarioError(f"--workers {args.workers}: at least one worker is needed", scenario.file)
    out = Path(args.out) if args.out else Path("results") / f"{scenario.name}-tune"
    executor = make_executor(args.workers, args.scheduler)
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=spec.max_evaluations, unit="run", leave=False, dynamic_ncols=True, file=sys.stderr)

    def update(done, total, best):
        if bar is not None:
            bar.set_postfix(best=f"{best:.4g}", refresh=False)
            bar.update(done - bar.n)
    try:
        result = tune(scenario.path, spec, out, executor, plots=args.plots, progress=update)
    finally:
        if bar is not None:
            bar.close()
        executor.close()
    values = ", ".join(f"{k}={v:.6g}" for k, v in result.best.items())
    if not args.quiet:
        print(f"{scenario.name}: best {values} (cost {result.cost:.6g}, "
              f"{'meets every constraint' if result.feasible else 'constraints not met'}) after "
              f"{result.evaluations} evaluations ({result.message}); results in {out}/")
    if not result.feasible:
        worst = max(range(len(result.violations)), key=lambda i: result.violations[i], default=None)
        if worst is not None and result.violations[worst] > 0:
            print(f"cosim: constraint {worst + 1} ({spec.constraints[worst].signal}) is still exceeded by "
                  f"{result.violations[worst]:.6g}", file=sys.stderr)
        return 1
    return 0
