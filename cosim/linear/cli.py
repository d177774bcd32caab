"""The ``cosim linearize`` and ``cosim margins`` commands.

``cosim linearize SCENARIO --at T [--out DIR]`` prints the component models,
the poles and the stability verdict (as scheduled and in continuous time) and
writes ``linear.json``.  ``cosim margins SCENARIO --at T --break "a.y -> b.u"
[--break ...] --out DIR`` prints a table of margins and writes
``margins.json`` and ``bode.png``, ``nyquist.png``, ``disk_margin.png``.

Heavy imports (python-control, matplotlib) wait until a command runs.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

__all__ = ["register", "cmd_linearize", "cmd_margins"]


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (YAML)")
    p.add_argument("--at", type=float, required=True, metavar="T",
                   help="operating point: run the scenario to this time, s (a base-grid point)")
    p.add_argument("--hooks", action="append", default=[], metavar="MODULE",
                   help="import a module that registers analytic linearisation hooks (repeatable)")
    p.add_argument("--perturbation", type=float, default=1e-4, metavar="REL",
                   help="input perturbation relative to max(|u|, nominal) (default 1e-4)")
    p.add_argument("--horizon", type=int, default=128, metavar="STEPS",
                   help="steps recorded after each input pulse when identifying an FMU (default 128)")
    p.add_argument("--marginal-rate", type=float, default=0.0, metavar="RATE",
                   help="call poles growing no faster than RATE (1/s) marginal, not unstable (default 0)")
    p.add_argument("--base-step", type=float, metavar="S", help="replace the scenario's base step, s")
    p.add_argument("--step", dest="steps", action="append", default=[], metavar="COMPONENT=S",
                   help="replace a component's step, s (repeatable), e.g. --step ctrl=0.002")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="COMPONENT.PARAMETER=VALUE",
                   help="replace a parameter value (repeatable), e.g. --set balance.noise_std=0")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing but errors")


def register(sub) -> None:
    """Add the ``linearize`` and ``margins`` subcommands to the ``cosim`` parser."""
    lz = sub.add_parser("linearize", help="linearise a scenario at a time of its run; poles and stability")
    _common(lz)
    lz.add_argument("--out", "-o", help="output folder for linear.json (default: results/<scenario name>)")
    lz.set_defaults(func=cmd_linearize)

    mg = sub.add_parser("margins", help="gain, phase, delay and disk margins at broken connections")
    _common(mg)
    mg.add_argument("--break", dest="breaks", action="append", required=True, metavar='"a.y -> b.u"',
                    help="connection at which a loop is broken (repeatable: several loops, MIMO)")
    mg.add_argument("--out", "-o", required=True, help="output folder for margins.json and the plots")
    mg.add_argument("--no-plots", action="store_true", help="do not draw plots")
    mg.set_defaults(func=cmd_margins)


def _system(args):
    from ..scenario import load_scenario
    from ..system import build_system
    from .variants import parse_parameter_overrides, parse_step_overrides, with_parameters, with_steps

    scenario = load_scenario(args.scenario)
    if args.base_step is not None or args.steps:
        scenario = with_steps(scenario, args.base_step, parse_step_overrides(args.steps))
    if args.sets:
        scenario = with_parameters(scenario, parse_parameter_overrides(args.sets))
    return build_system(scenario)


def _linearize(args, system):
    from .components import Perturbation
    from .system import linearize

    return linearize(system, args.at, Perturbation(relative=args.perturbation, horizon=args.horizon),
                     hook_modules=args.hooks, marginal_rate=args.marginal_rate)


def _z(p: complex) -> str:
    if abs(p.imag) < 1e-12 * max(1.0, abs(p)):
        return f"{p.real:.6g}"
    return f"{p.real:.6g}{p.imag:+.6g}j"


def _print_poles(label: str, poles, discrete: bool, limit: int = 12) -> None:
    import numpy as np

    poles = np.asarray(poles)
    if discrete:
        zero = np.abs(poles) < 1e-10
        shown = sorted(poles[~zero], key=lambda p: -abs(p))
        extra = f"; {int(zero.sum())} at z = 0 (values held by the schedule)" if zero.any() else ""
    else:
        shown = sorted(poles, key=lambda p: -p.real)
        extra = ""
    listed = ", ".join(_z(p) for p in shown[:limit]) + (", ..." if len(shown) > limit else "")
    print(f"  {label}: {listed or '(none)'}{extra}")


def cmd_linearize(args) -> int:
    """Handler of ``cosim linearize``; returns the exit code."""
    system = _system(args)
    lin = _linearize(args, system)
    out = Path(args.out) if args.out else Path("results") / system.scenario.name
    out.mkdir(parents=True, exist_ok=True)
    path = out / "linear.json"
    path.write_text(_dump(lin.as_dict()))
    if args.quiet:
        return 0
    s = lin.scheduled
    print(f"{system.scenario.name}: linearised at t = {lin.time:g} s")
    for m in lin.components.values():
        cons = "" if math.isnan(m.consistency) else f", consistency {m.consistency:.1e}"
        print(f"  {m.name}: {m.method}, {m.order} states, step {m.step:g} s{cons}")
        for w in m.warnings:
            print(f"    warning: {w}")
    print(f"as scheduled ({system.scenario.experiment.algorithm}, period {s.period} x {s.base_step:g} s):")
    _print_poles(f"poles z at dt = {s.dt:g} s", lin.poles, True)
    print(f"  verdict: {lin.verdict}")
    if lin.growth_note():
        print(f"  {lin.growth_note()}")
    if lin.continuous is not None:
        print("continuous time (no sampling):")
        _print_poles("poles s (1/s)", lin.continuous_poles, False)
        print(f"  verdict: {lin.continuous_verdict}")
    else:
        print(f"continuous time: {lin.continuous_note}")
    print(f"written: {path}")
    return 0


def cmd_margins(args) -> int:
    """Handler of ``cosim margins``; returns the exit code."""
    from .margins import margins_at
    from .system import resolve_breaks

    system = _system(args)
    resolve_breaks(system, args.breaks)  # a wrong name fails before anything runs
    lin = _linearize(args, system)
    report = margins_at(lin, args.breaks)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = report.as_dict()
    data["linearization"] = {"scheduled": lin.as_dict()["scheduled"], "continuous": lin.as_dict()["continuous"],
                             "warnings": lin.warnings}
    written = [out / "margins.json"]
    if not args.no_plots:
        written += report.plot(out)
        data["plots"] = [str(p) for p in written[1:]]
    written[0].write_text(_dump(data))
    if not args.quiet:
        print(f"{system.scenario.name}: margins at t = {lin.time:g} s; closed loop as scheduled: "
              f"{lin.verdict.status}"
              + (f", in continuous time: {lin.continuous_verdict.status}" if lin.continuous is not None else ""))
        if lin.growth_note():
            print(lin.growth_note())
        print(report.table())
        for w in lin.warnings:
            print(f"warning: {w}")
        print(f"written: {', '.join(str(p) for p in written)}")
    return 0


def _clean(obj):
    """Plain JSON values: numpy scalars and arrays unpacked, non-finite numbers as null."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, complex):
        return [_clean(obj.real), _clean(obj.imag)]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _dump(data) -> str:
    return json.dumps(_clean(data), indent=2, allow_nan=False)
