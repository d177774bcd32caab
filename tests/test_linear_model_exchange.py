"""Model-exchange FMUs linearised from their state derivatives (cosim.linear.derivatives).

References: the coefficients of the C test lag (``x' = a x + b u``, ``y = c x``,
``yd = a x + b u``), its zero-order hold ``e^(a h)`` and the closed-loop pole
``a - b c k`` under a gain ``-k``; the supplier actuator's force loop
``F_int' = w (F_cmd - F_int)`` (``w = 2 pi f_c``, ``F_rod = F_int``, read from
``components/supplier_actuator/src/linear_actuator.c``) and its co-simulation
build, identified by pulses.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import replace

import numpy as np
import pytest

from cosim.linear import linearize
from cosim.linear.components import linearize_component, real_inputs, real_outputs
from cosim.linear.derivatives import StateDerivativeModel, state_derivative_model
from cosim.linear.operating import OperatingPoint, system_of

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="the C test FMUs need gcc")

A, B, C = -2.0, 3.0, 0.5  # the lag's coefficients in these tests

LAG = f"""
    experiment: {{stop: 2.0, step: 0.1}}
    components:
      lag: {{fmu: lag.fmu, tolerance: 1.0e-10, parameters: {{a: {A}, b: {B}, c: {C}, x: 0.5, u: 1.0}}}}
"""

LAG_LOOP = f"""
    experiment: {{stop: 2.0, step: 0.1}}
    components:
      plant: {{fmu: lag.fmu, tolerance: 1.0e-10, parameters: {{a: {A}, b: {B}, c: {C}, x: 0.5}}}}
      ctrl:  {{fmu: gain.fmu, parameters: {{k: -2.0, offset: 0.25}}}}
    connections: [plant.y -> ctrl.u, ctrl.y -> plant.u]
"""


def _lag_jacobians():
    """Rows x' then the outputs x, y, yd; columns x then u."""
    return (np.array([[A]]), np.array([[B]]), np.array([[1.0], [C], [A]]), np.array([[0.0], [0.0], [B]]))


@pytest.mark.parametrize("version", [2, 3])
def test_lag_jacobians_are_its_coefficients(cfmu, scenario, version):
    cfmu("LagME", version, as_="lag.fmu")
    system = system_of(scenario(LAG))
    comp = system.components["lag"]
    with OperatingPoint(system, at=0.5) as op:
        slave = op.slaves["lag"]
        model = state_derivative_model(slave, real_inputs(comp.desc), real_outputs(comp.desc))
        assert model.method == "differences" and model.states == ("x",) and model.outputs == ("x", "y", "yd")
        for got, want in zip((model.A, model.B, model.C, model.D), _lag_jacobians()):
            assert np.allclose(got, want, rtol=0, atol=1e-8)
        assert model.consistency < 1e-8 and not model.warnings

        lin = linearize_component(comp, slave)
        assert lin.method == "derivatives" and lin.order == 1 and not lin.warnings
        c = lin.continuous
        for got, want in zip((c.A, c.B, c.C, c.D), _lag_jacobians()):
            assert np.allclose(got, want, rtol=0, atol=1e-8)
        assert lin.A[0, 0] == pytest.approx(math.exp(A * 0.1), rel=1e-12)  # zero-order hold
        assert lin.B[0, 0] == pytest.approx((math.exp(A * 0.1) - 1.0) / A * B, rel=1e-10)
        # checked against the pulses through CVode (relative tolerance 1e-10)
        assert lin.consistency < 1e-6


def test_directional_derivatives_are_used_when_provided(cfmu, scenario):
    """The FMU's directional derivatives (here the lag's exact ones) replace the differences."""
    cfmu("LagME", 2, as_="lag.fmu")
    system = system_of(scenario(LAG))
    desc = system.components["lag"].desc
    vr = {v.name: v.vr for v in desc.variables}
    exact = {("der(x)", "x"): A, ("der(x)", "u"): B, ("x", "x"): 1.0, ("y", "x"): C, ("yd", "x"): A,
             ("yd", "u"): B}
    exact = {(vr[i], vr[j]): value for (i, j), value in exact.items()}
    calls = []

    def directional(unknowns, knowns, seed):
        calls.append([k.name for k in knowns])
        return [sum(exact.get((u.vr, k.vr), 0.0) * s for k, s in zip(knowns, seed)) for u in unknowns]

    with OperatingPoint(system, at=0.5) as op:
        slave = op.slaves["lag"]
        slave.desc = replace(slave.desc, provides_directional_derivative=True, by_name=desc.by_name)
        slave.directional_derivative = directional
        model = state_derivative_model(slave, real_inputs(desc), real_outputs(desc))
    assert model.method == "directional" and math.isnan(model.consistency)
    assert calls == [["x"], ["u"]]
    for got, want in zip((model.A, model.B, model.C, model.D), _lag_jacobians()):
        assert np.array_equal(got, want)


def test_an_fmu_that_cannot_save_its_state_is_linearised_unchecked(cfmu, scenario):
    """Without getFMUstate there is no identification to check against; states and inputs are still set back."""
    cfmu("LagME", 2, as_="lag.fmu")
    system = system_of(scenario(LAG))
    comp = system.components["lag"]
    with OperatingPoint(system, at=0.5) as op:
        slave = op.slaves["lag"]
        slave.desc = comp.desc = replace(comp.desc, can_get_set_state=False, by_name=comp.desc.by_name)
        x0, u0 = slave.continuous_states(), slave.get_value(comp.variable("u"))
        lin = linearize_component(comp, slave)
        assert lin.method == "derivatives" and not lin.warnings
        assert lin.consistency < 1e-8  # the differences' own check only
        assert np.allclose(lin.continuous.A, [[A]], rtol=0, atol=1e-8)
        assert np.array_equal(slave.continuous_states(), x0) and slave.get_value(comp.variable("u")) == u0


def test_minimal_part_drops_the_modes_the_loop_cannot_see():
    """The supplier's second state (x2' = 0 in first order) is neither moved nor seen."""
    w = 2 * math.pi * 40.0
    model = StateDerivativeModel(A=np.diag([-w, 0.0]), B=np.array([[w, 0.0], [0.0, 0.0]]),
                                 C=np.array([[1.0, 0.0]]), D=np.zeros((1, 2)), states=("F", "dF"),
                                 inputs=("F_cmd", "v"), outputs=("F_rod",), x0=np.zeros(2), method="differences")
    (a, b, c, d), hidden = model.minimal()
    assert a.shape == (1, 1) and a[0, 0] == pytest.approx(-w, rel=1e-12)
    assert (c @ b)[0, 0] == pytest.approx(w, rel=1e-12) and b[0, 1] == 0.0
    assert hidden == pytest.approx([0.0])
    lag = replace(model, A=np.array([[A]]), B=np.array([[B, 0.0]]), C=np.array([[C]]), states=("x",))
    (a, b, c, d), hidden = lag.minimal()
    assert a is lag.A and b is lag.B and c is lag.C and hidden.size == 0  # minimal: states kept as they are
    static = replace(model, A=np.zeros((0, 0)), B=np.zeros((0, 2)), C=np.zeros((1, 0)), D=np.ones((1, 2)),
                     states=())
    (a, b, c, d), hidden = static.minimal()
    assert a.shape == (0, 0) and np.array_equal(d, np.ones((1, 2)))


SUPPLIER = {"F_max": 1.08891, "dFdt_max": 273.674, "P_max": 0.3, "f_c": 40.0, "s_min": -770.0, "s_max": 770.0}


def test_supplier_actuator_model_exchange_matches_its_co_simulation_build(tmp_path, scenario):
    """Force loop w / (s + w), w = 2 pi 40 rad/s, at a held 0.3 kN demand well inside every limit."""
    from components.supplier_actuator.build import build_variant

    for name in ("supplier_actuator_me2", "supplier_actuator_cs2"):
        build_variant(name, tmp_path)
    params = ", ".join(f"{k}: {v}" for k, v in {**SUPPLIER, "F_cmd": 0.3, "s": 10.0, "v": 20.0}.items())
    system = system_of(scenario(f"""
        experiment: {{stop: 1.0, step: 1.0e-3}}
        components:
          me: {{fmu: supplier_actuator_me2.fmu, tolerance: 1.0e-10, parameters: {{{params}}}}}
          cs: {{fmu: supplier_actuator_cs2.fmu, parameters: {{{params}}}}}
    """))
    w = 2 * math.pi * 40.0
    with OperatingPoint(system, at=0.2) as op:
        me = linearize_component(system.components["me"], op.slaves["me"], outputs=["F_rod"])
        cs = linearize_component(system.components["cs"], op.slaves["cs"], outputs=["F_rod"])
    assert me.method == "derivatives" and cs.method == "identified"
    assert me.inputs == cs.inputs == ("F_cmd", "s", "v")
    assert me.order == 1 and not me.warnings  # the unused second-order state is left out
    assert me.continuous.poles() == pytest.approx([-w], rel=1e-9)
    s = 2j * math.pi * np.array([1.0, 10.0, 40.0, 200.0])
    analytic = w / (s + w)
    got_me = np.array([me.continuous(x)[0, 0] for x in s])
    got_cs = np.array([cs.continuous(x)[0, 0] for x in s])
    assert np.max(np.abs(got_me / analytic - 1.0)) < 1e-9
    assert np.max(np.abs(got_me / got_cs - 1.0)) < 1e-6
    # no path from the position and speed while the power and stroke limits are idle
    assert np.max(np.abs(me.continuous.B[:, 1:])) == 0.0 and np.max(np.abs(me.continuous.D)) == 0.0
    # against the pulses through CVode, whose absolute tolerance is not small beside 1e-4 kN pulses
    assert me.consistency < 1e-3


def test_closed_loop_poles_of_a_loop_through_a_model_exchange_lag(cfmu, scenario):
    """u = 0.25 - 2 y: continuous pole a - 2 b c = -5 /s; sampled e^(a h) - 2 c (1 - e^(a h)) b / -a."""
    cfmu("LagME", 2, as_="lag.fmu")
    cfmu("Gain", 2, as_="gain.fmu")
    lin = linearize(scenario(LAG_LOOP), at=0.5)
    assert lin.components["plant"].method == "derivatives"
    assert lin.continuous_poles == pytest.approx([A - 2.0 * B * C], rel=1e-9)
    e = math.exp(A * 0.1)
    assert lin.verdict.spectral_radius == pytest.approx(abs(e - 2.0 * C * (e - 1.0) / A * B), rel=1e-9)


@pytest.mark.parametrize("version", [2, 3])
def test_co_simulation_after_linearising_is_bit_identical(cfmu, scenario, version):
    """The lag's input is held at its start value (not connected): a perturbation left behind would stay."""
    cfmu("LagME", version, as_="lag.fmu")
    system = system_of(scenario(LAG))
    lag = system.components["lag"]
    watched = [lag.variable(n) for n in ("x", "y", "yd", "u")]
    with OperatingPoint(system, at=0.5) as probed, OperatingPoint(system, at=0.5) as untouched:
        lin = linearize_component(lag, probed.slaves["lag"])
        assert lin.method == "derivatives"
        runs = []
        for op in (probed, untouched):
            values = []
            for k in range(op.step_index, op.step_index + 10):
                op.algorithm.step(k)
                values.append([op.slaves["lag"].get_value(v) for v in watched])
            runs.append((np.array(values), op.slaves["lag"].continuous_states()))
    (first, x_first), (second, x_second) = runs
    assert first[-1, 0] != first[0, 0]  # the state moves
    assert np.array_equal(first, second) and np.array_equal(x_first, x_second)
