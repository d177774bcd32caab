"""Analytic linear model of the MSS plant: acceleration derivatives against central differences
of Pinocchio's ABA and against its analytical derivatives; the hook's sampled model against the
identified step response of the plant FMU; stuck joints held; the Case 3 loop with the hook."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from components.build import build_slave_file
from components.plant.core import PlantCore
from components.plant.friction import DEFAULT_FRICTION, NO_FRICTION
from components.plant.linearization import INPUTS, OUTPUTS, acceleration_derivatives, linearize_plant
from components.plant.plant_fmu import plant_core

ROOT = Path(__file__).resolve().parents[1]
SLAVE = ROOT / "components" / "plant" / "plant_fmu.py"
DEG = math.pi / 180.0
CASE3_POSE = (2.2, 2.0, 0.75, -20.0 * DEG, 30.0 * DEG, 0.0)


def _moving_plant(friction=NO_FRICTION, drags: bool = False) -> PlantCore:
    """Case 3 pose, every joint moving (faster than the stick velocity), loads on the store."""
    plant = PlantCore(friction=friction)
    q = plant.set_pose(CASE3_POSE)
    rng = np.random.default_rng(7)
    v = rng.choice([-1.0, 1.0], 6) * rng.uniform(0.05, 0.5, 6)
    tau = plant.arm.gravity_torques(q) + rng.normal(0.0, 5.0, 6)
    drag3, drag4 = (rng.normal(0.0, 30.0, 3), rng.normal(0.0, 30.0, 3)) if drags else (None, None)
    plant.set_inputs(tau, rng.normal(0.0, 50.0, 6), drag3, drag4)
    plant.reset(q, v)
    return plant


def _central(function, x0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Jacobian of ``function`` at ``x0`` by central differences with per-entry steps."""
    columns = []
    for j, step in enumerate(steps):
        e = np.zeros_like(x0)
        e[j] = step
        columns.append((function(x0 + e) - function(x0 - e)) / (2.0 * step))
    return np.column_stack(columns)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ------------------------------------------------------------------ (a) accelerations
def test_acceleration_derivatives_match_aba_differences_and_pinocchio_derivatives():
    plant = _moving_plant()
    model, data, arm = plant.model, plant.model.createData(), plant.arm
    q, v = plant.q.copy(), plant.v.copy()
    inputs = np.asarray(plant.get_state().inputs)
    tau, wrench = inputs[:6], inputs[6:12]
    fext = arm.zero_forces()
    arm.store_force(wrench, fext)
    da_dq, da_dv, da_du = acceleration_derivatives(plant)

    # independent of the module: central differences of pin.aba alone
    def aba(q_, v_, tau_, wrench_):
        forces = arm.zero_forces()
        arm.store_force(wrench_, forces)
        return pin.aba(model, data, q_, v_, tau_, forces).copy()

    fd_q = _central(lambda x: aba(x, v, tau, wrench), q, np.full(6, 1e-6))
    fd_v = _central(lambda x: aba(q, x, tau, wrench), v, np.full(6, 1e-6))
    fd_tau = _central(lambda x: aba(q, v, x, wrench), tau, np.full(6, 1e-3))
    fd_wrench = _central(lambda x: aba(q, v, tau, x), wrench, np.full(6, 1e-3))
    assert _relative(da_dq, fd_q) < 1e-6
    assert _relative(da_dv, fd_v) < 1e-6
    assert _relative(da_du[:, :6], fd_tau) < 1e-6
    assert _relative(da_du[:, 6:12], fd_wrench) < 1e-6  # the store wrench acts in balance axes
    # and Pinocchio's analytical derivatives, called on their own
    own = model.createData()  # the results are views of it: keep it alive
    ref_q, ref_v, minv = (m.copy() for m in pin.computeABADerivatives(model, own, q, v, tau, fext))
    assert _relative(da_dq, ref_q) < 1e-12 and _relative(da_dv, ref_v) < 1e-12
    assert _relative(da_du[:, :6], minv) < 1e-12


def test_acceleration_derivatives_with_slipping_friction_and_link_drags():
    """Viscous friction and the q-dependence of the drag efforts, against a from-scratch acceleration."""
    plant = _moving_plant(DEFAULT_FRICTION, drags=True)
    assert not plant.stuck.any()
    model, data, arm = plant.model, plant.model.createData(), plant.arm
    x0 = np.concatenate([plant.q, plant.v, plant.get_state().inputs])
    kinetic, viscous = np.array(DEFAULT_FRICTION.kinetic), np.array(DEFAULT_FRICTION.viscous)
    signs = np.sign(plant.v)

    def accel(x):
        q, v, tau, wrench, drag3, drag4 = x[:6], x[6:12], x[12:18], x[18:24], x[24:27], x[27:30]
        forces = arm.zero_forces()
        arm.store_force(wrench, forces)
        effort = tau - kinetic * signs - viscous * v + arm.link_drag_efforts(q, drag3, drag4)
        return pin.aba(model, data, q, v, effort, forces).copy()

    fd = _central(accel, x0, np.r_[np.full(12, 1e-6), np.full(18, 1e-3)])
    da_dq, da_dv, da_du = acceleration_derivatives(plant)
    assert _relative(da_dq, fd[:, :6]) < 1e-6
    assert _relative(da_dv, fd[:, 6:12]) < 1e-6
    assert _relative(da_du, fd[:, 12:]) < 1e-6
    assert np.abs(da_du[:, 12:]).max() > 1e-3  # the drags do act


# ------------------------------------------------------------------ (c) stuck joints
def test_stuck_joints_do_not_move_and_the_free_ones_follow_the_core():
    plant = PlantCore(friction=DEFAULT_FRICTION)
    q0 = plant.set_pose(CASE3_POSE)
    v0 = np.array([0.0, 0.0, 0.0, 0.0, 0.05, -0.05])
    plant.set_inputs(tau=plant.arm.gravity_torques(q0))
    plant.reset(q0, v0)
    stuck = plant.stuck
    assert stuck.tolist() == [True] * 4 + [False] * 2
    linear = linearize_plant(plant)
    assert linear.stuck == tuple(stuck)
    held = np.r_[stuck, stuck]
    assert not linear.A[held].any() and not linear.B[held].any()

    # a pulse on every input: the held joints' positions and rates stay where they are
    h = 1e-3
    big = np.zeros((30, 30))
    big[:12, :12], big[:12, 12:] = linear.A, linear.B
    step = scipy.linalg.expm(big * h)
    x = step[:12, 12:] @ np.ones(18)
    for _ in range(20):
        x = step[:12, :12] @ x
    y = linear.C @ x
    rows = [OUTPUTS.index(f"q[{i + 1}]") for i in range(4)] + [OUTPUTS.index(f"qd[{i + 1}]") for i in range(4)]
    assert not y[rows].any()
    assert np.abs(x[4:6]).min() > 1e-6  # the free joints did move

    # the free joints' rows: central differences of the core's own accelerations (mode unchanged)
    x0 = np.concatenate([q0, plant.v, plant.get_state().inputs])

    def accel(z):
        plant.set_inputs(z[12:18], z[18:24], z[24:27], z[27:30])
        plant.reset(z[:6], z[6:12])
        assert plant.stuck.tolist() == stuck.tolist()
        return plant.a[4:].copy()

    fd = _central(accel, x0, np.r_[np.full(12, 1e-7), np.full(18, 1e-4)])
    analytic = np.hstack([linear.A[10:12], linear.B[10:12]])
    free_columns = np.r_[np.arange(6), 10, 11, np.arange(12, 30)]  # a stuck joint's rate is zeroed by the core
    assert _relative(analytic[:, free_columns], fd[:, free_columns]) < 1e-6


def test_outputs_are_those_of_the_core_and_it_is_left_unchanged():
    plant = _moving_plant(DEFAULT_FRICTION, drags=True)
    before = plant.get_state()
    outputs = np.concatenate([plant.q, plant.v, plant.balance_wrench, plant.pose, plant.velocity])
    linear = linearize_plant(plant)
    assert plant.get_state() == before
    assert np.array_equal(np.concatenate([plant.q, plant.v, plant.balance_wrench, plant.pose, plant.velocity]),
                          outputs)
    # q and qd are the state; the balance wrench answers f_store at once (-1: the sting holds the store)
    assert np.allclose(linear.C[:12], np.eye(12)) and not linear.D[:12].any()
    rows = [OUTPUTS.index(f"w_bal[{i + 1}]") for i in range(6)]
    columns = [INPUTS.index(f"f_store[{i + 1}]") for i in range(6)]
    w_from_a = linear.D[np.ix_(rows, columns)] + np.eye(6)
    assert np.abs(w_from_a).max() > 1e-3  # and through the accelerations it causes


def test_models_along_a_moving_trajectory_reproduce_the_pulse_responses_of_the_core():
    """Time-varying check: sampled models at each step of the nominal motion against pulses of the core.

    A model frozen at the start drifts from the responses of the moving arm;
    chaining the models of every step (each at its midpoint) must not.
    """
    plant = _moving_plant(drags=True)
    h, steps = 5e-4, 16
    start = plant.get_state()
    u0 = np.asarray(start.inputs)

    def outputs() -> np.ndarray:
        return np.concatenate([plant.q, plant.v, plant.balance_wrench, plant.pose, plant.velocity,
                               [plant.joint_margin, plant.workspace_margin, plant.link3_length]])

    def pulse(j: int, du: float) -> np.ndarray:
        plant.set_state(start)
        u = u0.copy()
        u[j] += du
        rows = []
        for k in range(steps):
            plant.step(h, u[:6], u[6:12], u[12:15], u[15:18])
            rows.append(outputs())
            u = u0
        return np.array(rows)

    sizes = 1e-4 * np.maximum(np.abs(u0), 1.0)
    measured = np.stack([(pulse(j, du) - pulse(j, -du)) / (2.0 * du) for j, du in enumerate(sizes)], axis=2)

    def sampled(linear):
        big = np.zeros((30, 30))
        big[:12, :12], big[:12, 12:] = linear.A, linear.B
        e = scipy.linalg.expm(big * h)
        return e[:12, :12], e[:12, 12:]

    plant.set_state(start)
    models = []
    for _ in range(steps + 1):
        models.append(linearize_plant(plant))
        plant.step(h)
    maps = [sampled(m) for m in models]
    chained, frozen = np.empty_like(measured), np.empty_like(measured)
    x_chained = x_frozen = None
    for k in range(steps):
        a_mid, b_mid = (0.5 * (p + n) for p, n in zip(maps[k], maps[k + 1]))
        x_chained = b_mid if k == 0 else a_mid @ x_chained
        x_frozen = maps[0][1] if k == 0 else maps[0][0] @ x_frozen
        after = models[k + 1]
        chained[k] = after.C @ x_chained + (after.D if k == 0 else 0.0)
        frozen[k] = models[0].C @ x_frozen + (models[0].D if k == 0 else 0.0)
    # relative to each output's and input's largest response, as the identification measures it
    scale = np.abs(measured * sizes).max(axis=(0, 2))[:, None] / sizes[None, :]
    scale[scale == 0.0] = 1.0
    assert np.max(np.abs(chained - measured) / scale) < 1e-4
    assert np.max(np.abs(frozen - measured) / scale) > 10 * np.max(np.abs(chained - measured) / scale)


# ------------------------------------------------------------------ (b) the FMU
@pytest.fixture(scope="module")
def plant_scenario(tmp_path_factory) -> Path:
    """A scenario of the plant FMU alone, held at rest by the gravity torques (friction off)."""
    folder = tmp_path_factory.mktemp("plant_linearization")
    fmu = build_slave_file(SLAVE, folder, force=True)
    core = plant_core(5.0, False, 1e-3, 0.0)
    tau = core.arm.gravity_torques(core.set_pose(CASE3_POSE))
    pose = ", ".join(f"{name}: {value!r}" for name, value in zip(("x0", "y0", "z0", "yaw0", "pitch0", "roll0"),
                                                                   map(float, CASE3_POSE)))
    efforts = ", ".join(f'"tau[{i + 1}]": {float(t)!r}' for i, t in enumerate(tau))
    path = folder / "plant.yaml"
    path.write_text(f"experiment: {{stop: 1.0, step: 1.0e-3}}\n"
                    f"components:\n"
                    f"  plant: {{fmu: {fmu}, parameters: {{friction: false, substep: 1.0e-3, {pose}, {efforts}}}}}\n"
                    f"connections: []\n")
    return path


def test_hook_matches_the_identified_step_response_of_the_fmu(plant_scenario):
    from cosim.linear.components import Perturbation, _relative_difference, _response, linearize_component
    from cosim.linear.operating import OperatingPoint, system_of

    system = system_of(plant_scenario)
    perturbation = Perturbation(horizon=16)
    with OperatingPoint(system, 0.01) as op:
        component, slave = system.components["plant"], op.slaves["plant"]
        analytic = linearize_component(component, slave, perturbation, use_hooks=True)
        identified = linearize_component(component, slave, perturbation, use_hooks=False)
    assert analytic.method == "analytic" and identified.method == "identified"
    assert analytic.continuous is not None and analytic.order == 12
    # against the measured pulse responses (the hook's check) and against the ERA model of them
    assert analytic.consistency < 5e-5
    scale = np.maximum(np.abs(analytic.u0), 1.0)
    responses = [_response(m.A, m.B, m.Cw, m.Dw, 16) for m in (analytic, identified)]
    assert _relative_difference(*responses, scale) < 5e-5


# ------------------------------------------------------------------ (d) Case 3 loop
@pytest.mark.slow
def test_case3_closed_loop_with_the_analytic_plant():
    from cosim.linear import Perturbation, linearize, with_parameters
    from cosim.scenario import load_scenario

    fmus = ROOT / "fmus"
    if not all((fmus / f"{name}.fmu").exists() for name in ("mss_plant", "force_controller", "balance")):
        pytest.skip("the MSS FMUs are not built (cosim build)")
    scenario = with_parameters(load_scenario(ROOT / "scenarios" / "case3-realistic.yaml"),
                               {"balance": {"noise_std": 0.0, "lsb": 0.0}, "plant": {"friction": False},
                                "controller": {"friction_model": 0.0}})
    lin = linearize(scenario, at=0.01, perturbation=Perturbation(horizon=32),
                    hook_modules=["components.plant.linearization"])
    plant = lin.components["plant"]
    assert plant.method == "analytic" and plant.order == 12
    # the frozen-time model of the moving arm drifts from its pulse responses (0.19 over 16 ms), no more
    assert plant.consistency < 0.3
    assert 0.99 < np.abs(lin.poles).max() < 1.02  # 1.0095 at 3.8 Hz when measured
