"""The ``cosim`` command line.

``cosim run SCENARIO --out DIR``, ``cosim validate SCENARIO``, ``cosim info FMU``
and ``cosim build``.  Exit codes: 0 success, 1 the run failed, 2 a user error
(bad scenario, bad FMU, bad arguments).  User errors print one line per
problem on stderr and no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from . import __version__
from .errors import CosimError, ScenarioError

__all__ = ["main"]

EXIT_OK, EXIT_FAILED, EXIT_USER = 0, 1, 2


def _err(msg: str) -> None:
    print(f"cosim: error: {msg}", file=sys.stderr)


def _progress_bar(quiet: bool, total_hint: str):
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=0, unit="step", desc=total_hint, leave=False, dynamic_ncols=True, file=sys.stderr)

    def update(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


def _flatten(metrics: dict, prefix: str = "", depth: int = 2) -> list[tuple[str, object]]:
    """Scalar metrics as ``(dotted.key, value)``, nested dicts down to ``depth`` levels."""
    out: list[tuple[str, object]] = []
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and depth > 0:
            out.extend(_flatten(value, name + ".", depth - 1))
        elif isinstance(value, (int, float, str, bool)):
            out.append((name, value))
    return out


def _cmd_run(args) -> int:
    from .execution import run
    from .scenario import load_scenario
    from .system import build_system

    scenario = load_scenario(args.scenario)
    if args.stop is not None:
        from dataclasses import replace
        exp = replace(scenario.experiment, stop=args.stop)
        if exp.stop <= exp.start or (exp.stop_ns - exp.start_ns) % exp.step_ns:
            raise ScenarioError(f"--stop {args.stop:g} is not a grid point after the start time", scenario.file)
        scenario = replace(scenario, experiment=exp)
    if args.realtime is not None and not (math.isfinite(args.realtime) and args.realtime > 0):
        raise ScenarioError(f"--realtime {args.realtime:g}: the factor must be a positive number", scenario.file)
    system = build_system(scenario)
    out = Path(args.out) if args.out else Path("results") / scenario.name
    update, close = _progress_bar(args.quiet, scenario.name)
    try:
        result = run(system, out, mat=True if args.mat else None, plots=not args.no_plots, progress=update,
                     realtime=args.realtime)
    finally:
        close()
    s = result.summary
    if not args.quiet:
        rate = s.as_dict()["realtime_factor"]
        print(f"{scenario.name}: {s.status}, {s.steps} steps to t={s.end_time:.6g} s in {s.wall_time_s:.3f} s"
              + (f" ({rate:.1f}x real time)" if rate else "") + f"; results in {out}/")
    if s.realtime and not args.quiet:
        rt = s.realtime
        print(f"  real time x{rt['factor']:g}: {rt['overruns']} of {rt['steps']} steps overran"
              + (f", worst {rt['max_overrun_s'] * 1e3:.3g} ms late" if rt["overruns"] else ""))
    if s.metrics and not args.quiet:
        flat = _flatten(s.metrics)
        for k, v in flat[:30]:
            print(f"  {k}: {v:.6g}" if isinstance(v, float) else f"  {k}: {v}")
        if len(flat) > 30:
            print(f"  ... {len(flat) - 30} more in summary.json")
    if s.report_error:
        _err(f"the report failed: {s.report_error}")
        if s.status != "failed":
            return EXIT_FAILED
    if s.status == "failed":
        _err(_from_scenario(args.scenario, s.error["message"] if s.error else "run failed"))
        print(f"cosim: rows computed before the failure are in {out / 'results.csv'}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


_MARKS = {"ok": "[ok]  ", "warn": "[warn]", "fail": "[FAIL]", "info": "[--]  "}


def _validate_fmu(args) -> int:
    from .fmi.description import Need, swap_checklist

    try:
        needs = tuple(Need.parse(n) for n in args.needs or ())
    except ValueError as exc:
        _err(str(exc))
        return EXIT_USER
    checks = swap_checklist(args.scenario, needs, args.like)
    failed = [c for c in checks if c.status == "fail"]
    warned = [c for c in checks if c.status == "warn"]
    verdict = "cannot be swapped in as it is" if failed else "can be swapped in"
    notes = ", ".join(f"{n} {w}" for n, w in ((len(failed), "failed"),
                                              (len(warned), "warning" if len(warned) == 1 else "warnings")) if n)
    print(f"{args.scenario}: {verdict}" + (f" ({notes})" if notes else ""))
    if not args.quiet or failed:
        for c in checks:
            if args.quiet and c.status != "fail":
                continue
            print(f"  {_MARKS[c.status]} {c.item}" + (f": {c.detail}" if c.detail else ""))
    return EXIT_USER if failed else EXIT_OK


def _cmd_validate(args) -> int:
    from .scenario import load_scenario
    from .system import build_system
    from .graph import stepping_order

    if str(args.scenario).lower().endswith(".fmu"):
        return _validate_fmu(args)
    if args.needs or args.like:
        _err("--needs and --like apply to an FMU, not a scenario")
        return EXIT_USER
    scenario = load_scenario(args.scenario)
    system = build_system(scenario)
    if not args.quiet:
        exp = scenario.experiment
        print(f"{scenario.file}: valid")
        print(f"  {len(system.components)} components, {len(system.connections)} connections, "
              f"{len(system.recorded)} recorded variables, {len(system.events)} events")
        print(f"  {exp.n_steps} steps of {exp.step:g} s from {exp.start:g} to {exp.stop:g} s ({exp.algorithm})")
        order = " -> ".join("(" + ", ".join(g) + ")" if len(g) > 1 else g[0] for g in stepping_order(system))
        print(f"  stepping order: {order}")
        for loop in system.loops:
            print(f"  algebraic loop, solved by iteration: {loop.cycle}")
    return EXIT_OK


def _cmd_export(args) -> int:
    from .ssp import export_ssp

    out = export_ssp(args.scenario, args.ssp)
    if not args.quiet:
        print(f"{out}: SSP 1.0 package of {args.scenario}")
    return EXIT_OK


def _cmd_info(args) -> int:
    from .fmi.description import load_fmu

    d = load_fmu(args.fmu)
    if args.json:
        print(json.dumps({
            "fmu": str(d.path), "fmi_version": d.fmi_version, "model_name": d.model_name,
            "co_simulation": d.has_co_simulation, "model_exchange": d.has_model_exchange,
            "can_get_set_state": d.can_get_set_state,
            "variables": [{"name": v.name, "causality": v.causality, "variability": v.variability,
                           "type": v.type, "unit": v.unit_name, "start": v.start,
                           "description": v.description} for v in d.variables],
            "dependencies": {k: (list(v) if v is not None else None) for k, v in d.dependencies.items()},
        }, indent=2, default=str))
        return EXIT_OK
    kinds = ", ".join(k for k, on in (("co-simulation", d.has_co_simulation), ("model exchange", d.has_model_exchange)) if on)
    print(f"{d.path}")
    print(f"  model {d.model_name!r}, FMI {d.fmi_version} ({kinds}), generated by {d.generation_tool or 'unknown'}")
    print(f"  can save/restore state: {'yes' if d.can_get_set_state else 'no'}; "
          f"directional derivatives: {'yes' if d.provides_directional_derivative else 'no'}")
    rows = [("name", "causality", "variability", "type", "unit", "start", "depends on")]
    order = {"parameter": 0, "calculatedParameter": 1, "input": 2, "output": 3, "local": 4, "independent": 5}
    shown = [v for v in d.variables if args.all or v.causality in ("parameter", "input", "output", "structuralParameter")]
    for v in sorted(shown, key=lambda v: order.get(v.causality, 9)):
        deps = ""
        if v.causality == "output":
            dd = d.dependencies.get(v.name)
            deps = "all inputs" if dd is None else (", ".join(dd) if dd else "-")
        start = "" if v.start is None else str(v.start)
        rows.append((v.name, v.causality, v.variability, v.type, v.unit_name, start[:14], deps[:40]))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for j, r in enumerate(rows):
        print("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        if j == 0:
            print("  " + "  ".join("-" * w for w in widths))
    hidden = len(d.variables) - len(shown)
    if hidden:
        print(f"  ({hidden} local/other variables not shown; --all shows them)")
    return EXIT_OK


def _cmd_build(args) -> int:
    try:
        from components.build import build_all
    except ImportError as exc:
        _err(f"the project's components cannot be built here: {exc}")
        return EXIT_USER
    from components.registry import BuildError

    out = Path(args.out)
    try:
        paths = build_all(out, names=args.names or None, force=args.force)
    except BuildError as exc:
        _err(str(exc))
        return EXIT_USER
    if not args.quiet:
        for p in paths:
            print(p)
    return EXIT_OK


def _cmd_sweep(args) -> int:
    from .sweep import command

    return command(args)


def _cmd_tune(args) -> int:
    from .tune import command

    return command(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cosim", description="Co-simulation of FMUs wired by a scenario file.")
    p.add_argument("--version", action="version", version=f"cosim {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = sub.add_parser("run", help="run a scenario and write its results")
    r.add_argument("scenario", help="scenario file (YAML, or an SSP package .ssp / .ssd)")
    r.add_argument("--out", "-o", help="output folder (default: results/<scenario name>)")
    r.add_argument("--mat", action="store_true", help="also write results.mat for MATLAB")
    r.add_argument("--no-plots", action="store_true", help="do not draw plots")
    r.add_argument("--stop", type=float, help="stop time, s (overrides the scenario)")
    r.add_argument("--realtime", nargs="?", const=1.0, type=float, metavar="FACTOR",
                   help="pace the run to the wall clock, FACTOR simulated seconds per second (default 1); "
                        "overruns are reported in summary.json")
    r.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no report")
    r.set_defaults(func=_cmd_run)

    v = sub.add_parser("validate", help="check a scenario without running it, or an FMU before swapping it in")
    v.add_argument("scenario", help="scenario (YAML, .ssp, .ssd), or an .fmu: a checklist for swapping it in")
    v.add_argument("--needs", nargs="+", metavar="VAR:CAUSALITY:UNIT",
                   help="FMU: variables the wiring needs, e.g. F_cmd:input:kN F_rod:output:N")
    v.add_argument("--like", metavar="FMU", help="FMU: the FMU it replaces (inputs/outputs need counterparts)")
    v.add_argument("--quiet", "-q", action="store_true")
    v.set_defaults(func=_cmd_validate)

    x = sub.add_parser("export", help="write a scenario as an SSP package (.ssp) with its FMUs")
    x.add_argument("scenario", help="scenario file (YAML, .ssp, .ssd)")
    x.add_argument("--ssp", required=True, metavar="OUT.ssp", help="the package to write")
    x.add_argument("--quiet", "-q", action="store_true")
    x.set_defaults(func=_cmd_export)

    i = sub.add_parser("info", help="list the variables of an FMU")
    i.add_argument("fmu")
    i.add_argument("--all", action="store_true", help="also show local variables")
    i.add_argument("--json", action="store_true", help="machine-readable output")
    i.set_defaults(func=_cmd_info)

    sw = sub.add_parser("sweep", help="run a scenario once per parameter set (grid or list), in parallel")
    sw.add_argument("scenario", help="scenario file (YAML)")
    sw.add_argument("--grid", "-g", required=True, help="grid file: 'grid' (combined), 'runs' (listed), 'fixed'")
    sw.add_argument("--out", "-o", help="output folder (default: results/<scenario name>-sweep)")
    sw.add_argument("--workers", "-j", type=int, help="local processes (default: one per core)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed scheduler, e.g. tcp://host:8786")
    sw.add_argument("--plots", action="store_true", help="also draw each run's plots")
    sw.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no summary line")
    sw.set_defaults(func=_cmd_sweep)

    t = sub.add_parser("tune", help="tune parameters (controller gains) against signal constraints")
    t.add_argument("scenario", help="scenario file (YAML)")
    t.add_argument("--spec", "-s", required=True, help="tuning spec: parameters with bounds, constraints, method")
    t.add_argument("--out", "-o", help="output folder (default: results/<scenario name>-tune)")
    t.add_argument("--workers", "-j", type=int, help="local processes (default: one per core)")
    t.add_argument("--scheduler", metavar="ADDRESS", help="evaluate on a Dask distributed scheduler")
    t.add_argument("--seed", type=int, help="random seed (overrides the spec)")
    t.add_argument("--max-evaluations", type=int, help="evaluation budget (overrides the spec)")
    t.add_argument("--plots", action="store_true", help="draw the plots of the best run")
    t.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no summary line")
    t.set_defaults(func=_cmd_tune)

    b = sub.add_parser("build", help="build the project's component FMUs into fmus/")
    b.add_argument("names", nargs="*", help="components to build (default: all)")
    b.add_argument("--out", default="fmus", help="output folder (default: fmus)")
    b.add_argument("--force", action="store_true", help="rebuild even if up to date")
    b.add_argument("--quiet", "-q", action="store_true")
    b.set_defaults(func=_cmd_build)

    from .linear.cli import register as register_linear_commands

    register_linear_commands(sub)  # linearize, margins
    return p


def _from_scenario(scenario, message: str) -> str:
    """``message`` led by the scenario file it came from, unless it already names it first."""
    return message if message.startswith(str(scenario)) else f"{scenario}: {message}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cosim`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ScenarioError as exc:
        for prob in exc.problems:
            print(f"cosim: error: {prob}", file=sys.stderr)
        return EXIT_USER
    except CosimError as exc:
        source = getattr(args, "scenario", None)
        _err(str(exc) if source is None else _from_scenario(source, str(exc)))
        return EXIT_USER if exc.user_error else EXIT_FAILED
    except KeyboardInterrupt:
        _err("interrupted")
        return 130


def entry() -> None:
    """Console entry point: run :func:`main` and exit with its code.

    The process leaves through ``os._exit`` after the exit handlers ran and
    the streams were flushed, skipping interpreter finalization: the Python
    objects of pythonfmu FMUs can be freed there after their shared library
    was unloaded, which was seen to abort a run that had succeeded
    ('free(): corrupted unsorted chunks').
    """
    import atexit
    import os

    try:
        code = main()
    except SystemExit as exc:  # argparse errors and --help
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    entry()
