"""Exact step maps of our pythonfmu FMUs through their Python code (components.common.core_linearization)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from components.common.core_linearization import StateVector, _minimal
from components.common.fmu_state import state_from_bytes, state_to_bytes

ROOT = Path(__file__).resolve().parent.parent


@dataclasses.dataclass(frozen=True)
class _Held:
    x: np.ndarray
    flag: bool


def test_serialized_states_keep_arrays_tuples_and_dataclasses():
    state = {"a": np.arange(6.0).reshape(2, 3), "t": (1.5, np.array([1, 2], dtype=np.int32)), "none": None,
             "d": _Held(np.array([0.25, math.inf]), True), "nan": math.nan, "s": np.float64(2.0), "v": [True, 3]}
    back = state_from_bytes(state_to_bytes(state))
    assert back["a"].shape == (2, 3) and back["a"].dtype == np.float64 and np.array_equal(back["a"], state["a"])
    assert isinstance(back["t"], tuple) and back["t"][1].dtype == np.int32
    assert isinstance(back["d"], _Held) and back["d"].flag is True and back["d"].x[1] == math.inf
    assert math.isnan(back["nan"]) and back["s"] == 2.0 and back["none"] is None and back["v"] == [True, 3]


def test_state_vector_takes_the_real_numbers_and_puts_them_back():
    template = {"arr": np.array([1.0, 2.0]), "pair": (3.0, np.array([4.0])), "mode": True, "count": 7,
                "gone": None, "nested": [{"f": 5.0}], "held": _Held(np.array([6.0]), False)}
    vec = StateVector(template)
    assert len(vec) == 6
    x = vec.values(template)
    assert x.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    other = vec.state(x * 10.0)
    assert isinstance(other["pair"], tuple) and other["mode"] is True and other["count"] == 7
    assert isinstance(other["held"], _Held) and other["held"].flag is False
    assert vec.values(other).tolist() == [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    assert template["arr"].tolist() == [1.0, 2.0] and template["held"].x.tolist() == [6.0]  # left alone


def test_minimal_drops_what_the_inputs_do_not_reach_or_the_outputs_do_not_see():
    # x0 <- u, x1 <- x0 (seen), x2 constant (eigenvalue 1, unreachable), x3 <- x0 but seen by nobody
    A = np.array([[0.5, 0, 0, 0], [0.2, 0.9, 0, 0], [0, 0, 1.0, 0], [0.1, 0, 0, 0.3]])
    B = np.array([[1.0], [0], [0], [0]])
    C = np.array([[0, 1.0, 0.7, 0]])
    D = np.zeros((1, 1))
    Am, Bm, Cm, Dm = _minimal(A, B, C, D)
    assert Am.shape == (2, 2) and np.array_equal(Am, A[:2, :2]) and np.array_equal(Cm, C[:, :2])
    for f in (0.01, 0.2):  # same transfer function
        z = np.exp(2j * np.pi * f)
        full = C @ np.linalg.solve(z * np.eye(4) - A, B)
        part = Cm @ np.linalg.solve(z * np.eye(2) - Am, Bm)
        assert abs(full - part).max() < 1e-14


@pytest.fixture(scope="module")
def case3():
    from cosim.linear import with_parameters
    from cosim.scenario import load_scenario

    return with_parameters(load_scenario(ROOT / "scenarios" / "case3-realistic.yaml"),
                           {"balance": {"noise_std": 0.0, "lsb": 0.0}, "plant": {"friction": False},
                            "controller": {"friction_model": 0.0}})


def test_controller_step_map_matches_its_pulses_and_does_not_depend_on_the_horizon(case3):
    from cosim.linear import Perturbation, linearize
    from cosim.linear.hooks import hook_for

    import components.controller.linearization  # noqa: F401  (registers the hook)

    assert hook_for("MssForceController") is not None
    short = linearize(case3, at=0.01, perturbation=Perturbation(horizon=16))
    long = linearize(case3, at=0.01, perturbation=Perturbation(horizon=32))
    ctrl = long.components["controller"]
    assert ctrl.method == "analytic" and ctrl.step == pytest.approx(1e-3)
    # the exact step map against the pulses of the live FMU over their first steps
    assert ctrl.consistency < 5e-3
    # every model in the loop is exact or exactly linear: the horizon no longer moves the poles
    rho_short, rho_long = np.abs(short.poles).max(), np.abs(long.poles).max()
    assert abs(rho_short - rho_long) < 1e-8



def test_controller_step_map_agrees_with_the_identified_controller(case3):
    """An independent check: the ERA fit of the pulses, on a controller it fits well.

    With the aerodynamic prediction on (``aero_model``), the identification of
    the pulses drops states and misses the 20 Hz response by 14 %, while the
    exact step map still meets the pulses over its first steps (test above);
    the comparison is made without it.
    """
    from cosim.linear import Perturbation, with_parameters
    from cosim.linear.components import linearize_component
    from cosim.linear.operating import OperatingPoint, system_of

    import components.controller.linearization  # noqa: F401  (registers the hook)

    system = system_of(with_parameters(case3, {"controller": {"aero_model": 0.0}}))
    reads = [c.src.name for c in system.connections if c.src_comp == "controller"]
    with OperatingPoint(system, 0.01) as op:
        component, slave = system.components["controller"], op.slaves["controller"]
        ctrl = linearize_component(component, slave, Perturbation(horizon=32), True, reads)
        identified = linearize_component(component, slave, Perturbation(horizon=32), False, reads)
    assert ctrl.method == "analytic" and identified.method == "identified"
    j, i = ctrl.inputs.index("w_meas[5]"), ctrl.outputs.index("tau[5]")

    def gain(model, f):  # of the step map: w_k = Cw x_k + Dw u_k, x_k+1 = A x_k + B u_k
        z = np.exp(2j * np.pi * f * model.step)
        return (model.Cw @ np.linalg.solve(z * np.eye(model.order) - model.A, model.B) + model.Dw)[i, j]

    for f in (20.0, 40.0, 80.0):
        assert abs(gain(identified, f) / gain(ctrl, f) - 1.0) < 0.05, f


def test_a_free_falling_store_on_an_ideal_rig_is_a_free_body():
    """Case 1 (wind off) with ideal balance and drives and the true store: the captive store is a free
    rigid body, six double integrators at z = 1.  With the controller's inputs of the sample before
    the operating point (as held at T) the linear loop had poles at |z| = 1 + 7e-5 instead."""
    from cosim.linear import Perturbation, linearize, with_parameters
    from cosim.scenario import load_scenario

    ideal = {"balance": {"ideal": True}, "plant": {"friction": False},
             "controller": {"friction_model": 0.0, "store_mass_model": 5.0, "balance_model": False,
                            "actuator_lag": False}}
    ideal.update({f"act{j}": {"ideal": True} for j in range(1, 7)})
    scenario = with_parameters(load_scenario(ROOT / "scenarios" / "case1-realistic.yaml"), ideal)
    lin = linearize(scenario, at=0.01, perturbation=Perturbation(horizon=32))
    radii = np.sort(np.abs(lin.poles))
    assert np.all(np.abs(radii[-12:] - 1.0) < 1e-6), radii[-14:]
    assert radii[-13] < 0.999 and lin.verdict.status == "marginal"
