"""Component identification and the realization tools, on systems known exactly."""

from __future__ import annotations

import dataclasses
import math
import shutil

import control
import numpy as np
import pytest

from cosim.fmi.description import load_fmu
from cosim.linear.components import Perturbation, linearize_component
from cosim.linear.errors import LinearizationError
from cosim.linear.realization import (column_errors, era, identify, sampled_from_step_map, step_map_from_sampled,
                                      zoh_to_continuous)
from cosim.linear.stability import continuous_verdict, discrete_verdict
from cosim.system import Component


# --- realization ------------------------------------------------------------------------------

def _markov(A, B, C, D, n):
    """Step-map responses of the sampled system (A, B, C, D): D' = C B + D, then C A^j B."""
    Cw, Dw = step_map_from_sampled(A, B, C, D)
    out = [Dw]
    x = B
    for _ in range(1, n):
        out.append(Cw @ x)
        x = A @ x
    return np.array(out)


def test_era_recovers_a_mimo_system():
    rng = np.random.default_rng(1)
    Ac = np.array([[-1.0, 4.0, 0.0], [-4.0, -1.0, 0.0], [0.0, 0.0, -0.2]])
    Bc, C, D = rng.normal(size=(3, 2)), rng.normal(size=(2, 3)), rng.normal(size=(2, 2))
    h = 0.05
    sys = control.c2d(control.ss(Ac, Bc, C, D), h, "zoh")
    real = era(_markov(sys.A, sys.B, sys.C, sys.D, 60))
    assert real.order == 3 and real.fit_error < 1e-10
    assert np.sort_complex(np.linalg.eigvals(real.A)) == pytest.approx(np.sort_complex(np.linalg.eigvals(sys.A)),
                                                                        abs=1e-10)
    C2, D2 = sampled_from_step_map(real.A, real.B, real.C, real.D)
    assert D2 == pytest.approx(D, abs=1e-10)
    Ac2, Bc2 = zoh_to_continuous(real.A, real.B, h)
    ident = control.ss(Ac2, Bc2, C2, D2)
    for s in (0.3j, 2.0j, 10.0j):
        assert ident(s) == pytest.approx(control.ss(Ac, Bc, C, D)(s), rel=1e-8)


def test_faint_input_is_realized_on_its_own():
    """Input 2 moves the output 1e6 times less than input 1; noise at 1e-10 of the big responses."""
    h = 0.01
    big = control.c2d(control.ss(control.tf([1e6], [1.0, 2.0])), h, "zoh")
    faint = control.c2d(control.ss(control.tf([400.0], [1.0, 30.0, 400.0])), h, "zoh")
    sys = control.append(big, faint)
    sys = control.ss(sys.A, sys.B, np.array([[1.0, 1.0]]) @ sys.C, [[0.0, 0.0]], h)  # one output, two inputs
    w = _markov(sys.A, sys.B, sys.C, sys.D, 80)
    w += 1e-10 * np.max(np.abs(w)) * np.random.default_rng(2).normal(size=w.shape)
    sizes = np.ones(2)
    joint = era(w, 1e-8, input_scale=sizes)
    assert column_errors(joint.A, joint.B, joint.C, w)[1] > 0.1  # the faint input is lost in one realization
    real = identify(w, 1e-8, input_scale=sizes)
    assert np.all(column_errors(real.A, real.B, real.C, w) < 1e-3) and real.fit_error < 1e-3
    assert real.order == 3


def test_era_of_a_static_map_has_no_state():
    w = np.zeros((20, 1, 2))
    w[0] = [[2.0, -1.0]]
    real = era(w)
    assert real.order == 0 and real.D.tolist() == [[2.0, -1.0]]


def test_zoh_inverse_refuses_what_no_continuous_system_samples_to():
    assert zoh_to_continuous(np.array([[-0.5]]), np.array([[1.0]]), 0.1) is None  # negative real pole
    assert zoh_to_continuous(np.array([[0.0]]), np.array([[1.0]]), 0.1) is None  # dead beat
    A, B = zoh_to_continuous(np.array([[math.exp(-0.2)]]), np.array([[1 - math.exp(-0.2)]]), 0.1)
    assert A[0, 0] == pytest.approx(-2.0) and B[0, 0] == pytest.approx(2.0)


def test_verdicts():
    assert discrete_verdict(np.array([0.5, -0.99]), 0.1).status == "stable"
    assert discrete_verdict(np.array([1.0, 0.3]), 0.1).status == "marginal"
    v = discrete_verdict(np.array([1.2j]), 0.1)
    assert v.status == "unstable" and v.max_real == pytest.approx(math.log(1.2) / 0.1)
    assert continuous_verdict(np.array([-1.0, 0.0])).status == "marginal"
    assert continuous_verdict(np.array([-1.0 + 5j, 1e-3])).status == "unstable"


def test_verdict_gives_the_fastest_mode_and_its_growth():
    dt, f = 1e-3, 5.0
    z = 1.01 * np.exp(2j * math.pi * f * dt)
    v = discrete_verdict(np.array([z, z.conjugate(), 0.5]), dt)
    assert v.status == "unstable" and v.frequency == pytest.approx(f, rel=1e-12)
    assert v.growth(0.1) == pytest.approx(1.01 ** 100, rel=1e-12)
    rate = math.log(1.01) / dt  # 9.95 1/s
    assert discrete_verdict(np.array([z]), dt, marginal_rate=1.01 * rate).status == "marginal"
    assert discrete_verdict(np.array([z]), dt, marginal_rate=0.99 * rate).status == "unstable"
    assert discrete_verdict(np.array([0.9]), dt, marginal_rate=50.0).status == "stable"
    c = continuous_verdict(np.array([0.3 + 2j * math.pi * 4, -5.0]), marginal_rate=0.5)
    assert c.status == "marginal" and c.frequency == pytest.approx(4.0) and c.growth(2.0) == pytest.approx(math.exp(0.6))
    assert continuous_verdict(np.array([0.6]), marginal_rate=0.5).status == "unstable"
    assert "at 5 Hz" in str(v) and "marginal up to" in str(discrete_verdict(np.array([z]), dt, 1.0))
    with pytest.raises(ValueError, match="marginal_rate"):
        discrete_verdict(np.array([z]), dt, marginal_rate=-1.0)


# --- identification through the Slave interface, with scripted FMUs ----------------------------

class ScriptedSlave:
    """A Python stand-in for a live slave of the LeadLag FMU: x+ = e^(ah) x + ..., y = c x + d u.

    ``stale`` makes y change only in do_step (as some exporters do); ``derivative``
    is what getDirectionalDerivative answers for dy/du.
    """

    def __init__(self, desc, a=-2.0, b=3.0, c=0.5, d=1.5, stale=False, derivative=None):
        self.desc = desc
        self.a, self.b, self.c, self.d = a, b, c, d
        self.stale = stale
        self.x, self.u, self.y = 0.4, 0.1, 0.0
        self.time = 1.0
        self._update()
        outer = self

        class Fmu:
            def getDirectionalDerivative(self, unknowns, knowns, seed):
                return [(outer.d if derivative is None else derivative) * seed[0]]

        self._fmu = Fmu()

    def _update(self):
        self.y = self.c * self.x + self.d * self.u

    def _guard(self, function, call, *args):
        return call(*args)

    def directional_derivative(self, unknowns, knowns, seed):
        return self._fmu.getDirectionalDerivative([v.vr for v in unknowns], [v.vr for v in knowns], list(seed))

    def get_state(self):
        return (self.x, self.u, self.y)

    def set_state(self, state):
        self.x, self.u, self.y = state

    def free_state(self, state):
        pass

    def set_value(self, var, value):
        if var.name == "u":
            self.u = value
            if not self.stale:
                self._update()

    def get_value(self, var):
        return {"u": self.u, "y": self.y, "x": self.x}[var.name]

    def do_step(self, t, h, may_roll_back=False):
        g = math.expm1(self.a * h)
        self.x += g * self.x + g / self.a * self.b * self.u
        self._update()
        return False


@pytest.fixture(scope="module")
def leadlag_desc(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("the C test FMUs need gcc")
    from tests.cfmus.build import build_fmu

    return load_fmu(build_fmu("LeadLag", out_dir=tmp_path_factory.mktemp("cfmus")))


def _component(desc, h=0.05):
    return Component("ll", desc, int(round(h * 1e9)), 1, [], None)


def test_identified_lead_lag_is_exact(leadlag_desc):
    slave = ScriptedSlave(leadlag_desc)
    model = linearize_component(_component(leadlag_desc), slave)
    assert model.order == 1 and not model.warnings
    assert model.consistency < 1e-9
    c = model.continuous
    assert c.A[0, 0] == pytest.approx(-2.0, rel=1e-9)
    assert (c.C @ c.B)[0, 0] == pytest.approx(1.5, rel=1e-9) and c.D[0, 0] == pytest.approx(1.5, rel=1e-9)
    assert (slave.x, slave.u) == (0.4, 0.1)  # left as found


def test_directional_derivative_disagreeing_with_the_step_map_is_flagged(leadlag_desc):
    desc = dataclasses.replace(leadlag_desc, provides_directional_derivative=True, by_name=leadlag_desc.by_name)
    good = linearize_component(_component(desc), ScriptedSlave(desc))
    assert not good.warnings
    bad = linearize_component(_component(desc), ScriptedSlave(desc, derivative=0.0))
    assert bad.warnings == ("'y' declares a dependency on u but does not change when it is set, only after a step",)


def test_outputs_updated_only_by_do_step_are_flagged(leadlag_desc):
    model = linearize_component(_component(leadlag_desc), ScriptedSlave(leadlag_desc, stale=True))
    assert any("does not change when it is set" in w for w in model.warnings)
    # the step map, which is what the master uses, is still right
    assert model.Dw[0, 0] == pytest.approx(0.5 * math.expm1(-0.1) / -2.0 * 3.0 + 1.5, rel=1e-9)


def test_undeclared_feedthrough_is_flagged(tmp_path_factory):
    """A 'Lag' whose y follows u at once, although its model description says y depends on nothing."""
    if shutil.which("gcc") is None:
        pytest.skip("the C test FMUs need gcc")
    from tests.cfmus.build import build_fmu

    lag = load_fmu(build_fmu("Lag", out_dir=tmp_path_factory.mktemp("cfmus")))
    model = linearize_component(_component(lag), ScriptedSlave(lag, d=1.5))
    assert model.warnings == ("'y' changes as soon as u is set but does not declare it in ModelStructure: "
                              "the master cannot see an algebraic loop through it",)
    assert not linearize_component(_component(lag), ScriptedSlave(lag, d=0.0)).warnings


def test_fmu_without_state_saving_needs_a_hook(leadlag_desc):
    desc = dataclasses.replace(leadlag_desc, can_get_set_state=False, by_name=leadlag_desc.by_name)
    with pytest.raises(LinearizationError, match="cannot save and restore its state.*register an analytic hook"):
        linearize_component(_component(desc), ScriptedSlave(desc))


def test_perturbation_settings_are_checked():
    with pytest.raises(ValueError):
        Perturbation(relative=0.0)
    with pytest.raises(ValueError):
        Perturbation(horizon=4)


# --- perturbation size and the step of the schedule period ----------------------------------------

class _DeadZoneProbe:
    """A one-input static map whose slope is 2 above a rate of 1e-5 and 0.5 below (a rest threshold)."""

    outputs = ("y",)

    def __init__(self, noise: float = 0.0):
        self.rng = np.random.default_rng(3) if noise else None
        self.noise = noise

    def pulse(self, j: int, du: float, steps: int, delay: int = 0) -> np.ndarray:
        out = np.zeros((steps, 1))
        out[0, 0] = (2.0 if abs(du) > 1e-5 else 0.5) * du
        if self.rng is not None:
            out[0, 0] = du + self.noise * self.rng.normal()  # rounding-level noise, no threshold
        return out


def test_a_threshold_between_perturbation_sizes_is_stepped_below():
    from cosim.linear.components import _markov, _smallest_agreeing

    p = Perturbation(relative=1e-4, horizon=8)
    probe, du, scale = _DeadZoneProbe(), np.array([1e-4]), np.array([1.0])
    measured = _markov(probe, du, 8)
    check = _markov(probe, du * p.check_factor, 8)
    assert measured[0, 0, 0] == pytest.approx(2.0) and check[0, 0, 0] == pytest.approx(2.0)  # both above: agree
    w, used, consistency, note = _smallest_agreeing(probe, measured, du, 0.0, scale, p)
    assert w[0, 0, 0] == pytest.approx(0.5) and used[0] == pytest.approx(1e-5) and consistency < 1e-12
    assert "threshold" in note


def test_noise_at_small_sizes_keeps_the_first_size():
    from cosim.linear.components import _markov, _smallest_agreeing

    p = Perturbation(relative=1e-4, horizon=8)
    probe, du, scale = _DeadZoneProbe(noise=1e-7), np.array([1e-4]), np.array([1.0])
    measured = _markov(probe, du, 8)
    w, used, consistency, note = _smallest_agreeing(probe, measured, du, 0.0, scale, p)
    assert w is measured and used[0] == 1e-4 and note == "" and consistency > p.tolerance


def test_input_matrices_of_a_later_step_are_fitted_to_the_same_state():
    from cosim.linear.components import _phase_inputs

    A = np.array([[0.9, 0.1], [0.0, 0.5]])
    C = np.array([[1.0, 0.0], [0.3, 1e-4]])
    B1 = np.array([[0.2, 1.0], [1.0, -3.0]])  # what the component applies at its 2nd step
    D1 = np.array([[0.0, 0.7], [0.1, 0.0]])
    w = [D1] + [C @ np.linalg.matrix_power(A, k - 1) @ B1 for k in range(1, 12)]
    B, D = _phase_inputs(A, C, np.array(w), np.ones(2))
    assert np.allclose(B, B1, rtol=1e-9, atol=1e-12) and np.array_equal(D, D1)


def test_phase_counts_the_component_steps_from_the_operating_point():
    from cosim.linear.discrete import _phase

    # decimation 2, operating point at macro step 5: the component steps at 6, 8, 10 ...
    assert [_phase(k, 5, 2) for k in (6, 8, 10)] == [0, 1, 2]
    assert [_phase(k, 4, 1) for k in (4, 5, 6)] == [0, 1, 2]


def test_phase_dependence_of_a_small_input_is_seen_on_its_own_scale():
    """A drive answers its demand rate 1e-5 as strongly as its joint angle; that answer tripling at its
    second step must still count as depending on the step (it decides the demand ramp's effect)."""
    from cosim.linear.components import _pairwise_difference, _relative_difference

    first = np.zeros((4, 1, 2))
    first[:, 0, 0] = [4190.0, 100.0, 10.0, 1.0]          # answer to q
    first[:, 0, 1] = [1.5e-5, 3e-7, 3e-8, 3e-9]           # answer to the demand rate
    second = first.copy()
    second[:, 0, 1] *= 3.0
    assert _relative_difference(first, second) > 1.0  # per input column normalised: seen here too
    assert _relative_difference(first, second, np.array([0.29, 3e4])) < 1e-3  # weighted by sizes: missed
    assert _pairwise_difference(first, second) == pytest.approx(2.0)
    rounding = first.copy()
    rounding[:, 0, 1] = 1e-20  # an input that does nothing but round
    assert _pairwise_difference(rounding, rounding * np.array([1.0, 5.0])) == 0.0
