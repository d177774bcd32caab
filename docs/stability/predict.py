"""Small-signal check of an MSS linearisation: the linear schedule against two co-simulations.

A step of one input channel (default: 1e-3 N on ``controller.w_des_ext[3]``)
is applied at the operating point ``--at``; the deviation of the stepped
co-simulation from the nominal one is compared with the response of the
linear schedule, output by output, as the largest error over a window
relative to the deviation's peak in that window.  Noise, the ADC and friction
are switched off in all three, as for the margins (docs/stability.md).

Run from the repository root::

    python docs/stability/predict.py scenarios/case3-realistic.yaml --at 0.01
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from cosim.execution import simulate  # noqa: E402
from cosim.linear import Perturbation, linearize, with_parameters  # noqa: E402
from cosim.scenario import EventSpec, load_scenario  # noqa: E402

LINEAR = {"balance": {"noise_std": 0.0, "lsb": 0.0}, "plant": {"friction": False},
          "controller": {"friction_model": 0.0}}
OUTPUTS = ("balance.w_meas[3]", "controller.tau[3]", "controller.tau[1]", "plant.q[3]", "balance.w_meas[1]")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--at", type=float, default=0.01, help="operating point, s")
    parser.add_argument("--channel", default="controller.w_des_ext[3]", help="input channel stepped")
    parser.add_argument("--size", type=float, default=1e-3, help="step size (SI units of the channel)")
    parser.add_argument("--horizon", type=int, default=32, help="identification horizon, steps")
    parser.add_argument("--windows", type=float, nargs="+", default=[0.01, 0.04, 0.11], help="s")
    args = parser.parse_args(argv)

    base = with_parameters(load_scenario(args.scenario), LINEAR)
    comp, _, var = args.channel.partition(".")
    stepped = replace(base, events=base.events + (EventSpec(args.at, ((comp, var, args.size),)),))
    lin = linearize(base, at=args.at, perturbation=Perturbation(horizon=args.horizon))
    r0, r1 = simulate(base).results, simulate(stepped).results
    sched = lin.scheduled
    k0 = int(round(args.at / sched.base_step))
    n = len(r0.time) - 1 - k0
    r = np.zeros((n, len(sched.inputs)))
    r[:, sched.inputs.index(args.channel)] = args.size
    y = sched.simulate(r)
    print(f"{base.name}: step of {args.size:g} on {args.channel} at t = {args.at:g} s; verdict {lin.verdict}")
    print("output".ljust(24) + "".join(f"{w * 1e3:>8.0f} ms" for w in args.windows) + "   peak deviation")
    for name in OUTPUTS:
        if name not in sched.outputs:
            continue
        measured = r1[name][k0:] - r0[name][k0:]
        predicted = y[:, sched.outputs.index(name)]
        cells = []
        for w in args.windows:
            m = min(int(round(w / sched.base_step)) + 1, len(measured))
            peak = np.max(np.abs(measured[:m]))
            cells.append(f"{100 * np.max(np.abs(predicted[:m] - measured[:m])) / peak:>9.2g}%" if peak else "        -")
        print(name.ljust(24) + "".join(cells) + f"   {np.max(np.abs(measured)):.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
