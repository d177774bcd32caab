"""Linearised stability and margins of wired scenarios, against known answers.

The C test FMUs are analytic systems: ``Lag`` (1/(s - a)), ``SecondOrder``
(wn^2 / (s^2 + 2 zeta wn s + wn^2), optionally with a cubic spring), ``Gain``,
``Adder2`` and ``LeadLag`` (a PI controller with a = 0).  Margins and poles
are compared with python-control on the transfer functions written by hand,
continuous and sampled with a zero-order hold (``c2d``), and the linear
schedule is compared with small-signal co-simulations.
"""

from __future__ import annotations

import math
import shutil
import warnings

import control
import numpy as np
import pytest

from cosim import simulate
from cosim.errors import StepError
from cosim.linear import (
    LinearizationError,
    Perturbation,
    UnknownConnectionError,
    linearize,
    loop_margins,
    margins_at,
)

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="the C test FMUs need gcc")


@pytest.fixture(autouse=True)
def _quiet_control():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        yield


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def nonzero(poles: np.ndarray) -> np.ndarray:
    """Poles of the schedule without the exact zeros of the held values."""
    return np.sort_complex(poles[np.abs(poles) > 1e-9])


# --- one sampled loop: a proportional gain around a second-order plant ---------------------

SECOND_ORDER_LOOP = """
    experiment: {{stop: 1.0, step: {h}}}
    components:
      plant: {{fmu: so.fmu, parameters: {{wn: 10.0, zeta: 0.2}}}}
      ctrl:  {{fmu: gain.fmu, parameters: {{k: -2.0}}}}
    connections:
      - plant.x -> ctrl.u
      - ctrl.y -> plant.u
"""


def test_second_order_loop_margins_and_poles_match_python_control(cfmu, scenario):
    """Gauss-Seidel steps the plant first, so the loop is exactly Kp * c2d(G, h, 'zoh')."""
    cfmu("SecondOrder", as_="so.fmu")
    cfmu("Gain", as_="gain.fmu")
    h = 0.01
    lin = linearize(scenario(SECOND_ORDER_LOOP.format(h=h)), at=0.5)
    report = margins_at(lin, ["plant.x -> ctrl.u"])
    G = control.tf([100.0], [1.0, 4.0, 100.0])

    L_sampled = 2.0 * control.c2d(G, h, "zoh")
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L_sampled)
    (s,) = report.scheduled
    assert s.dt == pytest.approx(h)
    assert rel(s.gain_margin, gm) < 0.01 and rel(s.phase_crossover, wpc) < 0.01
    assert rel(s.phase_margin, pm) < 0.01 and rel(s.gain_crossover, wgc) < 0.01
    dm, dgm, dpm = control.disk_margins(L_sampled, report.frequencies["scheduled"])
    assert rel(s.disk_margin, dm) < 0.01 and rel(s.disk_phase_margin, dpm) < 0.01
    assert rel(s.disk_gain_margin_db, dgm) < 0.01
    assert rel(s.delay_margin, math.radians(pm) / wgc) < 0.01
    ref = np.sort_complex(control.feedback(L_sampled, 1).poles())
    assert np.max(np.abs(nonzero(lin.poles) - ref)) < 0.01 * np.max(np.abs(ref))

    L = 2.0 * G
    _, pm_c, _, _, wgc_c, _ = control.stability_margins(L)
    (c,) = report.continuous
    assert math.isinf(c.gain_margin)  # a second-order loop never reaches -180 deg
    assert rel(c.phase_margin, pm_c) < 0.01 and rel(c.gain_crossover, wgc_c) < 0.01
    ref = np.sort_complex(control.feedback(L, 1).poles())
    assert np.max(np.abs(np.sort_complex(lin.continuous_poles) - ref)) < 0.01 * np.max(np.abs(ref))
    # the sample and hold costs phase: about h/2 of delay at the crossover
    assert s.phase_margin < c.phase_margin - 0.8 * math.degrees(wgc_c * h / 2)
    assert lin.verdict.stable and lin.continuous_verdict.stable


def test_three_lag_loop_continuous_margins(cfmu, scenario):
    """L = K/(s+1)^3: gain margin 8/K at sqrt(3) rad/s."""
    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.01}
        components:
          lag1: {fmu: lag.fmu}
          lag2: {fmu: lag.fmu}
          lag3: {fmu: lag.fmu}
          ctrl: {fmu: gain.fmu, parameters: {k: -2.0}}
        connections: [lag1.y -> lag2.u, lag2.y -> lag3.u, lag3.y -> ctrl.u, ctrl.y -> lag1.u]
    """)
    lin = linearize(path, at=0.2)
    report = margins_at(lin, ["lag3.y -> ctrl.u"])
    L = control.tf([2.0], [1.0, 3.0, 3.0, 1.0])
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L)
    (c,) = report.continuous
    assert rel(c.gain_margin, 4.0) < 0.01 and rel(gm, 4.0) < 1e-9
    assert rel(c.phase_crossover, math.sqrt(3.0)) < 0.01
    assert rel(c.phase_margin, pm) < 0.01 and rel(c.gain_crossover, wgc) < 0.01
    ref = np.sort_complex(control.feedback(L, 1).poles())
    assert np.max(np.abs(np.sort_complex(lin.continuous_poles) - ref)) < 0.01
    # breaking the loop elsewhere gives the same loop
    other = margins_at(lin, ["ctrl.y -> lag1.u"]).continuous[0]
    assert rel(other.gain_margin, 4.0) < 0.01


# --- a loop that is stable in continuous time but not as scheduled -----------------------------

LAG_LOOP = """
    experiment: {{stop: 2.0, step: {h}}}
    components:
      plant: {{fmu: lag.fmu}}
      ctrl:  {{fmu: gain.fmu, step: {hc}, parameters: {{k: -{k}}}}}
    connections: [plant.y -> ctrl.u, ctrl.y -> plant.u]
"""


@pytest.mark.parametrize("h, hc", [(0.1, 0.1), (0.01, 0.1)], ids=["single-rate", "controller-decimated"])
def test_high_gain_loop_unstable_only_because_of_its_step(cfmu, scenario, h, hc):
    """x' = -x - 30 x is stable; sampled every 0.1 s its pole is e^-0.1 - 30 (1 - e^-0.1) = -1.95."""
    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    lin = linearize(scenario(LAG_LOOP.format(h=h, hc=hc, k=30.0)), at=0.5)
    assert lin.continuous_verdict.stable
    assert lin.continuous_poles.real.max() == pytest.approx(-31.0, rel=1e-6)
    z = math.exp(-hc) - 30.0 * (1.0 - math.exp(-hc))
    assert lin.verdict.status == "unstable"
    assert lin.verdict.spectral_radius == pytest.approx(abs(z), rel=1e-6)
    assert lin.scheduled.period == round(hc / h)
    # the gain margin of the sampled loop says the same: below one, at the Nyquist frequency
    (s,) = margins_at(lin, ["plant.y -> ctrl.u"]).scheduled
    assert s.gain_margin == pytest.approx((1 + math.exp(-hc)) / (30.0 * (1 - math.exp(-hc))), rel=1e-6)
    assert s.phase_crossover == pytest.approx(math.pi / hc, rel=1e-9)


def test_same_gain_is_stable_at_a_short_step(cfmu, scenario):
    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    lin = linearize(scenario(LAG_LOOP.format(h=0.01, hc=0.01, k=30.0)), at=0.5)
    assert lin.verdict.stable
    assert lin.verdict.spectral_radius == pytest.approx(abs(math.exp(-0.01) - 30 * (1 - math.exp(-0.01))), rel=1e-6)


def test_unit_conversion_and_fmi3(cfmu, scenario):
    """The loop of the test above through an mm -> m connection (gain 1e-3), with FMI 3.0 FMUs."""
    cfmu("Lag", 3, as_="lag.fmu", units={"y": "mm"})
    cfmu("Gain", 3, as_="gain.fmu", units={"u": "m"})
    lin = linearize(scenario(LAG_LOOP.format(h=0.1, hc=0.1, k=30000.0)), at=0.5)
    assert lin.verdict.spectral_radius == pytest.approx(abs(math.exp(-0.1) - 30 * (1 - math.exp(-0.1))), rel=1e-6)
    assert lin.continuous_poles.real.max() == pytest.approx(-31.0, rel=1e-6)


def test_model_exchange_fmu_is_identified_through_its_integrator(cfmu, scenario):
    """A model-exchange Lag, integrated by the master, in the loop above with k = 5."""
    from tests.cfmus import build

    if "LagME" not in getattr(build, "TABLE_MODELS", {}):
        pytest.skip("no model-exchange test FMU here")
    cfmu("LagME", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    text = LAG_LOOP.format(h=0.1, hc=0.1, k=5.0).replace("{fmu: lag.fmu}", "{fmu: lag.fmu, tolerance: 1.0e-10}")
    lin = linearize(scenario(text), at=0.5)
    plant = lin.components["plant"]
    assert plant.order == 1 and not plant.warnings
    assert lin.continuous_poles.real.max() == pytest.approx(-6.0, rel=1e-3)
    assert lin.verdict.spectral_radius == pytest.approx(math.exp(-0.1) - 5 * (1 - math.exp(-0.1)), rel=1e-3)


# --- small-signal prediction against the co-simulation -------------------------------------------

def _predict_and_run(scenario, text: str, at: float, event: str, channel: str, step: float, output: str):
    """Deviation of ``output`` after a step of ``channel`` at ``at``: linear schedule and co-simulation."""
    base = scenario(text.format(events=""), "base.yaml")
    stepped = scenario(text.format(events=f"events: [{{time: {at}, set: {{{event}}}}}]"), "step.yaml")
    lin = linearize(base, at=at)
    r0, r1 = simulate(base).results, simulate(stepped).results
    k0 = int(round(at / lin.scheduled.base_step))
    n = len(r0.time) - 1 - k0
    r = np.zeros((n, len(lin.scheduled.inputs)))
    r[:, lin.scheduled.inputs.index(channel)] = step
    y = lin.scheduled.simulate(r)[:, lin.scheduled.outputs.index(output)]
    measured = r1[output][k0:] - r0[output][k0:]
    return lin, y, measured


def test_prediction_of_a_nonlinear_pi_loop(cfmu, scenario):
    """PI control of a cubic-spring oscillator around x = 0.5: a step of 0.01 in the reference."""
    for model, name in (("SecondOrder", "so"), ("LeadLag", "pi"), ("Adder2", "sum")):
        cfmu(model, as_=f"{name}.fmu")
    text = """
        experiment: {{stop: 5.0, step: 0.005}}
        components:
          sum:   {{fmu: sum.fmu, parameters: {{k1: 1.0, k2: -1.0, u1: 0.5}}}}
          pi:    {{fmu: pi.fmu, parameters: {{a: 0.0, b: 10.0, c: 1.0, d: 1.0}}}}
          plant: {{fmu: so.fmu, parameters: {{wn: 10.0, zeta: 0.5, eps: 1.0}}}}
        connections: [plant.x -> sum.u2, sum.y -> pi.u, pi.y -> plant.u]
        {events}
    """
    lin, y, measured = _predict_and_run(scenario, text, 4.0, "sum.u1: 0.51", "sum.u1", 0.01, "plant.x")
    assert lin.verdict.stable
    peak = np.max(np.abs(measured))
    assert peak > 0.009  # the step did move the plant
    error = np.max(np.abs(y - measured)) / peak
    assert error < 0.03
    # the linearisation saw the spring stiffened by 1 + 3 eps x^2 = 1.75: s^2 + 10 s + 175
    plant = lin.components["plant"]
    assert plant.order == 2
    assert np.sort_complex(plant.continuous.poles()) == pytest.approx(np.sort_complex(np.roots([1, 10, 175])),
                                                                      rel=1e-3)


def test_prediction_with_an_algebraic_loop(cfmu, scenario):
    """The loop add.y -> gain.u ~> gain.y -> add.u2 is solved at each step; the schedule solves it too."""
    for model, name in (("Lag", "lag"), ("Gain", "gain"), ("Adder2", "add")):
        cfmu(model, as_=f"{name}.fmu")
    text = """
        experiment: {{stop: 1.0, step: 0.01}}
        components:
          lag:   {{fmu: lag.fmu, parameters: {{b: -3.0}}}}
          add:   {{fmu: add.fmu, parameters: {{k2: -1.0}}}}
          gain:  {{fmu: gain.fmu, parameters: {{k: 0.5}}}}
          drive: {{fmu: add.fmu}}
        connections: [lag.y -> add.u1, gain.y -> add.u2, add.y -> gain.u, add.y -> drive.u1, drive.y -> lag.u]
        {events}
    """
    lin, y, measured = _predict_and_run(scenario, text, 0.3, "drive.u2: 0.1", "drive.u2", 0.1, "lag.y")
    assert lin.system.loops  # there is an algebraic loop
    assert np.max(np.abs(y - measured)) < 1e-6 * np.max(np.abs(measured))
    # continuous: x' = -x - 3 (x / 1.5)
    assert lin.continuous_poles.real.max() == pytest.approx(-3.0, rel=1e-6)


def test_prediction_multirate_jacobi(cfmu, scenario):
    """Jacobi ordering, the controller at twice the base step, a PI with feedthrough."""
    for model, name in (("SecondOrder", "so"), ("LeadLag", "pi"), ("Adder2", "sum")):
        cfmu(model, as_=f"{name}.fmu")
    text = """
        experiment: {{stop: 2.0, step: 0.005, algorithm: jacobi}}
        components:
          sum:   {{fmu: sum.fmu, parameters: {{k1: 1.0, k2: -1.0, u1: 0.2}}}}
          pi:    {{fmu: pi.fmu, step: 0.01, parameters: {{a: 0.0, b: 10.0, c: 1.0, d: 1.0}}}}
          plant: {{fmu: so.fmu, parameters: {{wn: 10.0, zeta: 0.3}}}}
        connections: [plant.x -> sum.u2, sum.y -> pi.u, pi.y -> plant.u]
        {events}
    """
    lin, y, measured = _predict_and_run(scenario, text, 1.0, "sum.u1: 0.25", "sum.u1", 0.05, "plant.x")
    assert lin.scheduled.period == 2
    assert np.max(np.abs(y - measured)) < 1e-6 * np.max(np.abs(measured))


# --- several loops at once ------------------------------------------------------------------------

def test_two_independent_loops_disk_margins(cfmu, scenario):
    """For decoupled loops the all-at-once disk margin is the smaller loop-at-a-time one."""
    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.05}
        components:
          p1: {fmu: lag.fmu}
          c1: {fmu: gain.fmu, parameters: {k: -3.0}}
          p2: {fmu: lag.fmu, parameters: {a: -2.0}}
          c2: {fmu: gain.fmu, parameters: {k: -10.0}}
        connections: [p1.y -> c1.u, c1.y -> p1.u, p2.y -> c2.u, c2.y -> p2.u]
    """)
    lin = linearize(path, at=0.1)
    report = margins_at(lin, ["p1.y -> c1.u", "p2.y -> c2.u"])
    one, two = report.scheduled
    both = report.scheduled_all
    assert both.disk_margin == pytest.approx(min(one.disk_margin, two.disk_margin), rel=0.01)
    for m, k, a in ((one, 3.0, -1.0), (two, 10.0, -2.0)):
        L = k * control.c2d(control.tf([1.0], [1.0, -a]), 0.05, "zoh")
        dm, _, _ = control.disk_margins(L, report.frequencies["scheduled"])
        assert rel(m.disk_margin, dm) < 0.01
    assert report.continuous_all.disk_margin == pytest.approx(
        min(m.disk_margin for m in report.continuous), rel=0.01)


# --- errors, checks and hooks ---------------------------------------------------------------------

def test_unknown_break_is_named(cfmu, scenario):
    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    lin = linearize(scenario(LAG_LOOP.format(h=0.1, hc=0.1, k=1.0)), at=0.0)
    with pytest.raises(UnknownConnectionError, match="'plant.y -> ctrl.v'.*did you mean 'plant.y -> ctrl.u'"):
        margins_at(lin, ["plant.y -> ctrl.v"])


def test_operating_point_off_the_grid(cfmu, scenario):
    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    with pytest.raises(ValueError, match="not a point of the base grid"):
        linearize(scenario(LAG_LOOP.format(h=0.1, hc=0.1, k=1.0)), at=0.25)


def test_perturbation_check_flags_a_strong_nonlinearity(cfmu, scenario):
    from cosim.linear import Perturbation

    cfmu("SecondOrder", as_="so.fmu")
    cfmu("Gain", as_="gain.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.01}
        components:
          plant: {fmu: so.fmu, parameters: {eps: 50.0, u: 0.0}}
          ctrl:  {fmu: gain.fmu, parameters: {u: 0.0}}
        connections: [ctrl.y -> plant.u]
    """)
    lin = linearize(path, at=0.0, all_outputs=True)  # plant.x and plant.v feed nothing
    assert lin.components["plant"].outputs == ("x", "v") and not lin.warnings
    coarse = linearize(path, at=0.0, perturbation=Perturbation(relative=0.02), all_outputs=True)
    assert coarse.components["plant"].consistency > 1e-3
    assert any("disagree" in w for w in coarse.warnings)


def test_analytic_hook_is_used_and_checked(cfmu, scenario):
    from cosim.linear import register_hook, unregister_hook
    from cosim.linear.hooks import AnalyticModel

    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    path = scenario(LAG_LOOP.format(h=0.1, hc=0.1, k=5.0))

    def lag(ctx, scale=1.0):
        a, b, c = (ctx.read(n) for n in ("a", "b", "c"))
        return AnalyticModel([[a * scale]], [[b]], [[1.0], [c]], [[0.0], [0.0]], inputs=("u",), outputs=("x", "y"))

    register_hook("Lag", lag)
    try:
        lin = linearize(path, at=0.5)
        plant = lin.components["plant"]
        assert plant.method == "analytic" and plant.consistency < 1e-9 and not plant.warnings
        assert lin.continuous_poles.real.max() == pytest.approx(-6.0, rel=1e-9)
        register_hook("Lag", lambda ctx: lag(ctx, scale=2.0))
        wrong = linearize(path, at=0.5)
        assert any("analytic model differs" in w for w in wrong.warnings)
        # right at the instant, slightly off later (what a model frozen on a moving trajectory looks like)
        register_hook("Lag", lambda ctx: lag(ctx, scale=1.01))
        drifting = linearize(scenario(LAG_LOOP.format(h=0.01, hc=0.01, k=5.0), "fine.yaml"), at=0.5)
        assert drifting.components["plant"].consistency < 1e-3
        assert any("departs from it" in w and "operating point moves" in w for w in drifting.warnings)
        assert not any("analytic model differs" in w for w in drifting.warnings)
        register_hook("Lag", lambda ctx: AnalyticModel([[0.0]], [[1.0]], [[1.0]], [[0.0]], ("u",), ("x",)))
        with pytest.raises(LinearizationError, match="lacks the outputs y"):
            linearize(path, at=0.5)
    finally:
        unregister_hook("Lag")


def test_an_analytic_model_is_checked_with_smaller_pulses_where_the_default_ones_leave_the_linear_range(
        cfmu, scenario):
    """A stiff cubic spring at x = 0: pulses of 2e-2 see it, the small-signal model and pulses of 2e-3 do not."""
    from cosim.linear import Perturbation, register_hook, unregister_hook
    from cosim.linear.hooks import AnalyticModel

    cfmu("SecondOrder", as_="so.fmu")
    cfmu("Gain", as_="gain.fmu")
    path = scenario("""
        experiment: {stop: 2.0, step: 0.1}
        components:
          plant: {fmu: so.fmu, parameters: {eps: 1000.0, u: 0.0}}
          ctrl:  {fmu: gain.fmu, parameters: {u: 0.0}}
        connections: [ctrl.y -> plant.u]
    """)

    def small_signal(ctx):  # the linear plant: eps x^3 has no slope at x = 0
        wn, zeta, k = (ctx.read(n) for n in ("wn", "zeta", "k"))
        return AnalyticModel([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]], [[0.0], [wn * wn * k]], np.eye(2),
                             np.zeros((2, 1)), inputs=("u",), outputs=("x", "v"))

    register_hook("SecondOrder", small_signal)
    try:
        coarse = Perturbation(relative=0.02)
        lin = linearize(path, at=0.0, perturbation=coarse, all_outputs=True)
        plant = lin.components["plant"]
        assert plant.method == "analytic" and plant.consistency < 1e-3
        assert any("reach past the component's linear range" in w and "agrees with pulses of 0.002 " in w
                   for w in plant.warnings)
        assert not any("analytic model differs" in w for w in plant.warnings)
        # without smaller sizes to try, the disagreement is reported
        stubborn = linearize(path, at=0.0, perturbation=Perturbation(relative=0.02, min_relative=0.01),
                             all_outputs=True)
        assert any("analytic model differs" in w for w in stubborn.components["plant"].warnings)
    finally:
        unregister_hook("SecondOrder")


@pytest.mark.parametrize("at, read_at", [(0.4, 0.5), (0.5, 0.7)], ids=["ctrl-steps-at-T", "ctrl-steps-after"])
def test_operating_point_gives_each_component_the_inputs_of_its_next_step(cfmu, scenario, at, read_at):
    """A controller stepping every 0.2 s holds at T the input of its last step; it is given that of its next.

    Gauss-Seidel, plant first: the controller stepping at t reads the plant's
    output at t + 0.1 (the plant has stepped), ``read_at``.
    """
    from cosim.linear.operating import OperatingPoint, system_of

    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    path = scenario(LAG_LOOP.format(h=0.1, hc=0.2, k=5.0).replace("{fmu: lag.fmu}", "{fmu: lag.fmu, parameters: {x0: 1.0}}"))
    r = simulate(path).results
    y_at = {round(float(t), 9): float(v) for t, v in zip(r.time, r["plant.y"])}
    system = system_of(path)
    with OperatingPoint(system, at) as op:
        ctrl, plant = op.slaves["ctrl"], op.slaves["plant"]
        u = ctrl.get_value(system.components["ctrl"].variable("u"))
        assert u == y_at[read_at] and u != y_at[round(read_at - 0.2, 9)]
        # the states are those at T: the plant's output and every slave's time
        assert plant.get_value(system.components["plant"].variable("y")) == y_at[at]
        assert plant.time == pytest.approx(at) and ctrl.time == pytest.approx(read_at - 0.1)  # its next step


def test_a_hooked_component_whose_check_pulses_fail_is_modelled_unchecked(cfmu, scenario):
    """A run that cannot go on past the operating point (a diverging law) still gets its hooked models."""
    from cosim.linear import register_hook, unregister_hook
    from cosim.linear.hooks import AnalyticModel

    cfmu("Faulty", as_="faulty.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          f: {fmu: faulty.fmu, parameters: {fail_time: 0.65, mode: 2}}
    """)
    register_hook("Faulty", lambda ctx: AnalyticModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                                      [[0.0]], inputs=("u",), outputs=("y",), dt=0.1))
    try:
        lin = linearize(path, at=0.5, perturbation=Perturbation(horizon=8))
    finally:
        unregister_hook("Faulty")
    model = lin.components["f"]
    assert model.method == "analytic" and math.isnan(model.consistency)
    assert any("pulses of the check failed" in w and "the model is unchecked" in w for w in model.warnings)
    with pytest.raises(StepError):  # without a hook the failure is the answer
        linearize(path, at=0.5, perturbation=Perturbation(horizon=8))


def test_installed_packages_declare_their_hook_modules():
    from cosim.linear.hooks import installed_hook_modules, load_hook_modules

    assert "components.plant.linearization" in installed_hook_modules()
    with pytest.raises(LinearizationError, match="hook module 'no_such_hooks' cannot be imported"):
        load_hook_modules(["no_such_hooks"])


def test_loop_margins_of_a_known_transfer_function():
    """Our crossover search agrees with python-control's polynomial method (continuous)."""
    L = control.tf([4.0], [1.0, 3.0, 3.0, 1.0]) * control.tf([1.0, 2.0], [1.0, 5.0])
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(L)
    m = loop_margins(L)
    assert rel(m.gain_margin, gm) < 1e-6 and rel(m.phase_crossover, wpc) < 1e-6
    assert rel(m.phase_margin, pm) < 1e-6 and rel(m.gain_crossover, wgc) < 1e-6
    assert rel(m.stability_margin, sm) < 1e-4
