"""Continuous-time linear model of the MSS plant at its present state, and its linearisation hook.

State ``x = [q, v]`` (12), inputs ``u = [tau (6), f_store (6), f_link3 (3),
f_link4 (3)]`` (the FMU's real inputs, in that order), outputs every real
output of the plant FMU (:data:`OUTPUTS`)::

    x' = A x + B u,    y = C x + D u

Dynamics (``A``, ``B``) come from Pinocchio's analytical derivatives of the
forward dynamics ``a = ABA(q, v, tau_eff, f_ext)``: ``da/dq``, ``da/dv`` and
``da/dtau = M^-1`` from ``computeABADerivatives``; the store wrench is an
external force on body 6, constant in the balance frame, so that
``da/df_store = M^-1 J_b^T`` with ``J_b`` the balance frame's Jacobian in its
own axes. The link drags enter as the efforts ``J^T w`` of their application
points (:meth:`ArmModel.link_drag_efforts`): linear in the drags, their
``q``-dependence is taken by central differences of that function.

Friction is frozen in the mode the core selects at the present state, as it
is frozen over a substep: a slipping joint adds ``-b`` (viscous) to
``da/dv`` and a constant Coulomb effort, which drops out of the linear model;
a joint stuck by stiction is held: its rows of the state equation are zero
(it neither moves nor accelerates), and the free joints' accelerations come
from the reduced equations ``M_ff a_f = (tau_eff - h)_f`` with the stuck
joints at rest, differentiated with ``computeRNEADerivatives``. The model
therefore holds as long as the mode does: not across a joint's stop or
break-away.

Outputs are differentiated by central differences of the core's own output
function (balance wrench from the store's Newton-Euler equations, pose in
tunnel axes with the store's attitude convention, store velocity, margins,
column length). The balance wrench depends on the acceleration and so on the
inputs (``D != 0``); sampled with a zero-order hold at the step ``h`` this is
the FMU's step map, whose outputs after a step are ``C x_{k+1} + D u_k``
(the inputs held over that step), with no direct feedthrough of inputs set
at a communication point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cosim.linear.hooks import AnalyticModel, HookContext, register_hook
from .core import PlantCore
from .plant_fmu import MssPlant, plant_core

__all__ = ["INPUTS", "OUTPUTS", "PlantLinearModel", "acceleration_derivatives", "linearize_plant", "plant_hook"]


def _names(base: str, count: int) -> tuple[str, ...]:
    return tuple(f"{base}[{i + 1}]" for i in range(count))


INPUTS = _names("tau", 6) + _names("f_store", 6) + _names("f_link3", 3) + _names("f_link4", 3)
"""Real inputs of the plant FMU, the columns of ``B`` and ``D``."""

OUTPUTS = (_names("q", 6) + _names("qd", 6) + _names("w_bal", 6) + _names("pose", 6) + _names("vel", 6)
           + ("margin_joint", "margin_workspace", "l_link3"))
"""Real outputs of the plant FMU, the rows of ``C`` and ``D``."""

_YAW_ROW = OUTPUTS.index("pose[4]")
_STATE_STEP = 1e-6
"""Central-difference step of q and v (rad, m; rad/s, m/s)."""
_INPUT_STEP = 1e-6
"""Central-difference step of the inputs, relative to max(1, |u|) (N m, N)."""


@dataclass(frozen=True)
class PlantLinearModel:
    """Continuous-time linear model of the plant: ``x' = A x + B u``, ``y = C x + D u``.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        12x12, 12x18, 39x12, 39x18 in the SI units of the FMU's variables
        (rows and columns as :data:`INPUTS` and :data:`OUTPUTS`).
    stuck : tuple of bool
        Joints held by stiction at the operating point (their state rows are zero).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    stuck: tuple[bool, ...]


def acceleration_derivatives(core: PlantCore) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Derivatives of the joint accelerations at the core's state, friction mode frozen.

    Parameters
    ----------
    core
        The plant at its operating point (state and held inputs set, e.g. by
        :meth:`PlantCore.reset` after :meth:`PlantCore.set_inputs`).

    Returns
    -------
    tuple of numpy.ndarray
        ``da/dq`` (6x6, 1/s2), ``da/dv`` (6x6, 1/s) and ``da/du`` (6x18) with
        ``u`` ordered as :data:`INPUTS`. Rows of stuck joints are zero.
    """
    model, arm = core.model, core.arm
    data = model.createData()
    q, v = core.q.copy(), core.v.copy()
    inputs = np.asarray(core.get_state().inputs, dtype=float)
    tau, store_wrench, drag3, drag4 = inputs[:6], inputs[6:12], inputs[12:15], inputs[15:18]
    friction = core.friction
    stuck = friction.stuck.copy() if friction.enabled else np.zeros(6, dtype=bool)
    free = ~stuck
    if not free.any():
        return np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, len(INPUTS)))
    viscous = friction.viscous * free if friction.enabled else np.zeros(6)
    coulomb = friction.kinetic * friction.direction if friction.enabled else np.zeros(6)

    drag_data = model.createData()

    def drag_efforts(at: np.ndarray, f3: np.ndarray, f4: np.ndarray) -> np.ndarray:
        return arm.link_drag_efforts(at, f3, f4, data=drag_data, floor_height=core.floor_height).copy()

    zero3 = np.zeros(3)
    d_drag_dq = np.empty((6, 6))
    for j in range(6):
        step = np.zeros(6)
        step[j] = _STATE_STEP
        plus, minus = drag_efforts(q + step, drag3, drag4), drag_efforts(q - step, drag3, drag4)
        d_drag_dq[:, j] = (plus - minus) / (2.0 * _STATE_STEP)
    unit = np.eye(3)
    d_drag_df3 = np.column_stack([drag_efforts(q, unit[i], zero3) for i in range(3)])
    d_drag_df4 = np.column_stack([drag_efforts(q, zero3, unit[i]) for i in range(3)])
    balance_jacobian = pin.computeFrameJacobian(model, data, q, arm.frame_ids["balance"], pin.LOCAL).copy()

    fext = arm.zero_forces()
    arm.store_force(store_wrench, fext)
    effort = tau - coulomb - viscous * v + drag_efforts(q, drag3, drag4)
    # generalised efforts per input (efforts on the joints, before M^-1)
    d_effort_du = np.hstack([np.eye(6), balance_jacobian.T, d_drag_df3, d_drag_df4])
    if free.all():
        # copied: Pinocchio returns views of data
        da_dq, da_dv, minv = (np.array(m) for m in pin.computeABADerivatives(model, data, q, v, effort, fext))
        return da_dq + minv @ d_drag_dq, da_dv - minv * viscous, minv @ d_effort_du
    # stuck joints held: M_ff a_f + h_f(q, v) = effort_f with a_s = 0; differentiate at the held accelerations
    accel = np.asarray(core.a, dtype=float).copy()
    accel[stuck] = 0.0
    did_dq, did_dv, mass = (np.array(m) for m in pin.computeRNEADerivatives(model, data, q, v, accel, fext))
    mass = np.triu(mass) + np.triu(mass, 1).T
    rows = np.hstack([d_drag_dq - did_dq, -np.diag(viscous) - did_dv, d_effort_du])[free]
    solved = np.linalg.solve(mass[np.ix_(free, free)], rows)
    out = np.zeros((6, 12 + len(INPUTS)))
    out[free] = solved
    return out[:, :6], out[:, 6:12], out[:, 12:]


def _outputs(core: PlantCore) -> np.ndarray:
    """The FMU's real outputs at the core's present state, :data:`OUTPUTS` order."""
    return np.concatenate([core.q, core.v, core.balance_wrench, core.pose, core.velocity,
                           [core.joint_margin, core.workspace_margin, core.link3_length]])


def _output_derivatives(core: PlantCore) -> tuple[np.ndarray, np.ndarray]:
    """``dy/dx`` and ``dy/du`` by central differences of the core's outputs; the core is restored."""
    saved = core.get_state()
    x0 = np.concatenate([saved.q, saved.v])
    u0 = np.asarray(saved.inputs, dtype=float)

    def evaluate(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        core.set_inputs(u[:6], u[6:12], u[12:15], u[15:18])
        core.reset(x[:6], x[6:])
        return _outputs(core)

    def difference(plus: np.ndarray, minus: np.ndarray, step: float) -> np.ndarray:
        change = plus - minus
        change[_YAW_ROW] = math.remainder(change[_YAW_ROW], 2.0 * math.pi)  # yaw is wrapped to (-pi, pi]
        return change / (2.0 * step)

    try:
        dy_dx = np.empty((len(OUTPUTS), 12))
        for j in range(12):
            step = np.zeros(12)
            step[j] = _STATE_STEP
            dy_dx[:, j] = difference(evaluate(x0 + step, u0), evaluate(x0 - step, u0), _STATE_STEP)
        dy_du = np.empty((len(OUTPUTS), len(INPUTS)))
        for j in range(len(INPUTS)):
            size = _INPUT_STEP * max(1.0, abs(u0[j]))
            step = np.zeros(len(INPUTS))
            step[j] = size
            dy_du[:, j] = difference(evaluate(x0, u0 + step), evaluate(x0, u0 - step), size)
    finally:
        core.set_state(saved)
    return dy_dx, dy_du


def linearize_plant(core: PlantCore) -> PlantLinearModel:
    """The continuous-time linear model of a plant at its present state and held inputs.

    Parameters
    ----------
    core
        The plant at its operating point; it is left in the same state.

    Returns
    -------
    PlantLinearModel
        See the module docstring for the friction mode and the outputs.

    Examples
    --------
    >>> plant = PlantCore()
    >>> q0 = plant.set_pose((2.2, 2.0, 0.75, -0.349, 0.524, 0.0))
    >>> plant.set_inputs(tau=plant.arm.gravity_torques(q0))
    >>> plant.reset(q0)
    >>> linearize_plant(plant).A.shape
    (12, 12)
    """
    stuck = core.stuck if core.friction.enabled else np.zeros(6, dtype=bool)
    da_dq, da_dv, da_du = acceleration_derivatives(core)
    A = np.zeros((12, 12))
    A[:6, 6:] = np.diag((~stuck).astype(float))  # q' = v, held joints stay put
    A[6:, :6], A[6:, 6:] = da_dq, da_dv
    B = np.zeros((12, len(INPUTS)))
    B[6:] = da_du
    dy_dx, dy_du = _output_derivatives(core)
    return PlantLinearModel(A, B, dy_dx, dy_du, tuple(bool(s) for s in stuck))


def plant_hook(ctx: HookContext) -> AnalyticModel:
    """Analytic linear model of a live plant FMU (:mod:`cosim.linear.hooks`).

    A core equal to the FMU's is built from its parameters, put at the joint
    state it outputs, with the inputs held over its next step.

    Parameters
    ----------
    ctx
        The operating point of the plant component.

    Returns
    -------
    AnalyticModel
        Continuous time (``dt = 0``), every real input and output.
    """
    core = plant_core(float(ctx.read("store_mass")), bool(ctx.read("friction")), float(ctx.read("substep")),
                      float(ctx.read("base_z")))
    u = np.array([float(ctx.inputs[name]) if name in ctx.inputs else float(ctx.read(name)) for name in INPUTS])
    core.set_inputs(u[:6], u[6:12], u[12:15], u[15:18])
    core.reset([float(ctx.read(f"q[{i}]")) for i in range(1, 7)], [float(ctx.read(f"qd[{i}]")) for i in range(1, 7)])
    linear = linearize_plant(core)
    return AnalyticModel(linear.A, linear.B, linear.C, linear.D, inputs=INPUTS, outputs=OUTPUTS)


# pythonfmu names the model after the slave class
register_hook(MssPlant.__name__, plant_hook)
