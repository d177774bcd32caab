"""Forward dynamics of the MSS plant with friction, external wrenches and its own integrator.

:class:`PlantCore` advances the joint state over a communication step with a
fixed internal substep (classical Runge-Kutta 4, substeps of length
``h / ceil(h / substep)``). Each substep

1. selects the friction mode (stuck joints, Coulomb signs) at its start
   (:mod:`components.plant.friction`),
2. integrates ``M(q) a = tau - h(q, v, f_ext) + tau_f`` with that mode frozen:
   Pinocchio's ABA when no joint is stuck, otherwise ABA with the holding
   efforts of the stuck joints (or the reduced solve, if fewer joints are
   free). The store wrench, held in balance axes, is an external force on
   body 6; the link drags, held in tunnel axes, enter as the joint efforts
   ``J^T w`` of their application points at the configuration of each RK4
   stage (:meth:`ArmModel.link_drag_efforts`),
3. ends early where a slipping joint's velocity reaches zero (the crossing
   located by linear interpolation of that velocity over the substep); the
   joint is stopped there and the rest of the substep is integrated in the
   friction mode selected anew.

With smooth inputs the integration is fourth order: over 0.5 s of Case-3
motion (1.2 m, 44 deg) a 1 ms substep is within 2e-8 N of a 10 us reference
without friction, and within about 2e-3 N with friction
(``benchmarks/case3.py --convergence``). Hence the 1 ms default.

Outputs at the end of a step are functions of the end state and of the
inputs held over that step: setting new inputs does not change them until the
next step (no direct feedthrough). The balance wrench is the wrench the sting
exerts on the store, from the store's Newton-Euler equations::

    w_bal = I_s (a_s - g) + v_s x* I_s v_s - w_aero

with the store's spatial inertia ``I_s``, spatial velocity ``v_s`` and
acceleration ``a_s`` in balance axes, at the balance moment centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from components.common.tunnel import WORKSPACE, Box, store_attitude_elements
from .friction import DEFAULT_FRICTION, FrictionParameters, StickSlipSolver
from .friction import solve_spd as _solve_spd
from .kinematics import StorePose, inverse_kinematics
from .model import ArmModel

__all__ = ["PlantCore", "PlantState"]

_MAX_STOPS_PER_SUBSTEP = 8
"""Joint stops located within one substep; later ones are stopped at its end."""
_SHORTEST_SEGMENT = 1e-9
"""Segments shorter than this (s) are not integrated: the joint is stopped where it is."""


@dataclass(frozen=True)
class PlantState:
    """Everything needed to resume a :class:`PlantCore` bit for bit.

    Parameters
    ----------
    q, v
        Joint positions and velocities.
    stuck
        Friction mode at the end of the last step.
    direction
        Coulomb signs at the end of the last step.
    inputs
        Held inputs: tau (6), store wrench (6), link-3 drag (3), link-4 drag (3).
    """

    q: tuple[float, ...]
    v: tuple[float, ...]
    stuck: tuple[bool, ...]
    direction: tuple[float, ...]
    inputs: tuple[float, ...]

    def as_dict(self) -> dict:
        """Plain lists (JSON-friendly; floats round-trip exactly)."""
        return {"q": list(self.q), "v": list(self.v), "stuck": list(self.stuck),
                "direction": list(self.direction), "inputs": list(self.inputs)}

    @classmethod
    def from_dict(cls, values: dict) -> "PlantState":
        """Inverse of :meth:`as_dict`."""
        return cls(tuple(map(float, values["q"])), tuple(map(float, values["v"])),
                   tuple(map(bool, values["stuck"])), tuple(map(float, values["direction"])),
                   tuple(map(float, values["inputs"])))


class PlantCore:
    """The MSS arm with the store on the balance, simulated forward in time.

    Parameters
    ----------
    arm
        The true arm and store (default :class:`ArmModel` with the 5 kg store).
    friction
        Joint friction; ``NO_FRICTION`` switches it off.
    substep
        Longest internal integration step (s); see the module docstring.
    workspace
        Box of the workspace margin and flag.
    floor_height
        Tunnel height of the floor (m), for the link-3 drag point and length.

    Examples
    --------
    >>> plant = PlantCore()
    >>> q0 = plant.set_pose((2.2, 2.0, 0.75, -0.349, 0.524, 0.0))   # thesis Case 3
    >>> plant.step(1e-3, plant.arm.gravity_torques(q0))
    """

    def __init__(
        self,
        arm: ArmModel | None = None,
        friction: FrictionParameters = DEFAULT_FRICTION,
        substep: float = 1e-3,
        workspace: Box = WORKSPACE,
        floor_height: float = 0.0,
    ) -> None:
        if not substep > 0.0:
            raise ValueError(f"substep must be positive, got {substep} s")
        self.arm = ArmModel() if arm is None else arm
        self.model = self.arm.model
        self.data = self.model.createData()
        self.substep = float(substep)
        self.workspace = workspace
        self.floor_height = float(floor_height)
        self.friction = StickSlipSolver(friction)
        self._balance_id = self.arm.frame_ids["balance"]
        self._top_id = self.arm.frame_ids["link3_top"]
        self._zero6 = np.zeros(6)
        self._lower = np.tril_indices(6, -1)
        self._fext = self.arm.zero_forces()  # the store wrench (body 6); the link drags enter as efforts
        # State y = [q, v]; q and v are views of it, so RK4 works on one 12-vector.
        self._y = np.zeros(12)
        self.q = self._y[:6]
        self.v = self._y[6:]
        self._tau = np.zeros(6)
        self._store_wrench = np.zeros(6)
        self._drag3 = np.zeros(3)
        self._drag4 = np.zeros(3)
        self.a = np.zeros(6)
        self.balance_wrench = np.zeros(6)
        self.pose = np.zeros(6)
        self.velocity = np.zeros(6)
        self.link3_length = 0.0
        # RK4 workspace: stage derivatives, stage state, effort buffers
        self._k = np.zeros((4, 12))
        self._stage_y = np.zeros(12)
        self._start_y = np.zeros(12)
        self._stage_q, self._stage_v = self._stage_y[:6], self._stage_y[6:]
        self._k_rows = tuple(self._k)
        self._scratch = np.zeros(12)
        self._rk4_weights = np.array([1.0, 2.0, 2.0, 1.0])
        self._effort = np.zeros(6)
        self._effort_base = np.zeros(6)
        self._gravity = self.model.gravity.linear.copy()
        self._stick_velocity = self.friction.parameters.stick_velocity
        self._free = True  # no joint stuck in the present substep
        self._stuck_joints: list[int] = []
        self._free_joints: list[int] = list(range(6))
        self._held_accel = np.zeros(6)
        self._held = False  # every joint stuck
        self._drag_key: tuple = ()  # q and floor height of the kept drag Jacobians
        self._drag4_id = self.arm.frame_ids["link4_drag"]
        self._drag_jacobians: tuple = ()
        self._drag_effort = np.zeros(6)
        self._drag4_effort = np.zeros(6)
        self._drag3_wrench = np.zeros(6)  # link-3 drag and its moment about link3_top
        self._drag3_xy = (0.0, 0.0)
        self._viscous = np.zeros(6)
        self._dragged = False
        self._store_cached = None
        self._store_inertia = pin.Inertia.Zero()
        lower = np.asarray(self.arm.limits.lower, dtype=float)
        upper = np.asarray(self.arm.limits.upper, dtype=float)
        self._limit_lower, self._limit_upper, self._limit_half = lower, upper, 0.5 * (upper - lower)
        self._update_outputs()

    # ------------------------------------------------------------- set-up
    def reset(self, q: Sequence[float], v: Sequence[float] | None = None) -> None:
        """Set the joint state (rad, m; rad/s, m/s) and recompute the outputs."""
        self.q[:] = q
        self.v[:] = 0.0 if v is None else v
        self._update_outputs()

    def set_pose(self, pose: StorePose | Sequence[float]) -> np.ndarray:
        """Put the store at rest at ``pose`` (inverse kinematics).

        Parameters
        ----------
        pose
            ``(x, y, z, yaw, pitch, roll)`` in tunnel axes (m, rad).

        Returns
        -------
        numpy.ndarray
            The joint positions.

        Raises
        ------
        UnreachablePoseError
            Names every violated joint limit or workspace bound.
        """
        q = inverse_kinematics(self.arm, pose, workspace=self.workspace)
        self.reset(q)
        return q

    def set_inputs(
        self,
        tau: Sequence[float] | None = None,
        store_wrench: Sequence[float] | None = None,
        link_drag_3: Sequence[float] | None = None,
        link_drag_4: Sequence[float] | None = None,
    ) -> None:
        """Hold new inputs (None keeps the present value) without stepping."""
        if tau is not None:
            self._tau[:] = tau
        if store_wrench is not None:
            self._store_wrench[:] = store_wrench
        if link_drag_3 is not None:
            self._drag3[:] = link_drag_3
        if link_drag_4 is not None:
            self._drag4[:] = link_drag_4
        drag3 = self._drag3.tolist()
        self._dragged = any(drag3) or any(self._drag4.tolist())
        self._drag3_wrench[:3] = drag3
        self._drag3_xy = (drag3[0], drag3[1])

    # -------------------------------------------------------------- stepping
    def step(
        self,
        h: float,
        tau: Sequence[float] | None = None,
        store_wrench_body: Sequence[float] | None = None,
        link_drag_3: Sequence[float] | None = None,
        link_drag_4: Sequence[float] | None = None,
    ) -> None:
        """Advance the plant by ``h`` seconds with inputs held constant.

        Parameters
        ----------
        h
            Step length (s).
        tau
            Joint efforts (N m; N for joint 3). None keeps the held value.
        store_wrench_body
            Aerodynamic wrench on the store at the balance centre in store
            axes: Fx, Fy, Fz (N), Mx, My, Mz (N m).
        link_drag_3, link_drag_4
            Drag on link 3 (column) and link 4 (pitch arms), tunnel axes (N).
        """
        if not h > 0.0:
            raise ValueError(f"step length must be positive, got {h} s")
        self.set_inputs(tau, store_wrench_body, link_drag_3, link_drag_4)
        count = max(1, math.ceil(h / self.substep - 1e-9))
        dt = h / count
        self.arm.store_force(self._store_wrench, self._fext)
        for i in range(count):
            self._substep(dt, moved=i > 0)
        self._update_outputs(store_placed=True)

    def _substep(self, dt: float, moved: bool) -> None:
        """One substep; it ends early where a slipping joint stops, and goes on from there.

        ``moved``: the state changed since the outputs were computed.
        """
        friction, y, v = self.friction, self._y, self.v
        if not friction.enabled:
            self._prepare_substep(self.q, v, moved)
            self._rk4(dt, placed=True)
            return
        start = self._start_y
        left = dt
        for _ in range(_MAX_STOPS_PER_SUBSTEP):
            self._prepare_substep(self.q, v, moved)
            start[:] = y
            self._rk4(left, placed=True)
            joint, fraction = self._first_stop(start[6:], v)
            if joint < 0:
                return
            if fraction * left > _SHORTEST_SEGMENT and fraction < 1.0:
                y[:] = start  # redo up to the stop
                self._rk4(fraction * left, placed=False)
                left -= fraction * left
            else:
                left = 0.0
            v[joint] = 0.0
            friction.clamp_reversals(v)
            moved = True
            if left <= _SHORTEST_SEGMENT:
                return
        # more stops than located: the rest in one piece, reversed joints stopped at its end
        self._prepare_substep(self.q, v, moved)
        self._rk4(left, placed=True)
        friction.clamp_reversals(v)

    def _first_stop(self, v_start: np.ndarray, v_end: np.ndarray) -> tuple[int, float]:
        """The slipping joint whose velocity crossed zero first, and when (fraction of the segment).

        Returns ``(-1, 1.0)`` when none did. The crossing is interpolated
        linearly between the segment ends.
        """
        friction = self.friction
        if min(np.multiply(v_end, friction.direction, out=self._effort).tolist()) >= 0.0:
            return -1, 1.0  # the common case: no velocity against its Coulomb sign
        joint, first = -1, 1.0
        for i, (a, b, d, c) in enumerate(zip(v_start.tolist(), v_end.tolist(), friction.direction.tolist(),
                                             friction.kinetic.tolist())):
            if d != 0.0 and b * d < 0.0 and c > 0.0:
                fraction = a / (a - b) if a * d > 0.0 else 0.0
                if joint < 0 or fraction < first:
                    joint, first = i, fraction
        return joint, first

    def _rk4(self, dt: float, placed: bool) -> None:
        """One classical RK4 step of ``dt`` on ``[q, v]`` with the frozen friction mode.

        ``placed``: the link drags of the present ``q`` are in the external forces.
        """
        y, ys, k, scratch = self._y, self._stage_y, self._k, self._scratch
        ys_q, ys_v = self._stage_q, self._stage_v
        k1, k2, k3, k4 = self._k_rows
        derivative = self._derivative
        half = 0.5 * dt
        derivative(self.q, self.v, k1, not placed)
        np.multiply(k1, half, out=scratch)
        np.add(y, scratch, out=ys)
        derivative(ys_q, ys_v, k2)
        np.multiply(k2, half, out=scratch)
        np.add(y, scratch, out=ys)
        derivative(ys_q, ys_v, k3)
        np.multiply(k3, dt, out=scratch)
        np.add(y, scratch, out=ys)
        derivative(ys_q, ys_v, k4)
        np.dot(self._rk4_weights, k, out=scratch)
        scratch *= dt / 6.0
        y += scratch

    def _prepare_substep(self, q: np.ndarray, v: np.ndarray, moved: bool = False) -> None:
        """Link drags in joint frames and the friction mode, at the substep start.

        The store force (entry 6 of the external forces) depends on the held
        inputs only and is set by the caller. ``moved``: ``q`` changed since
        the outputs were computed.
        """
        self._place_link_drags(q, moved)
        friction = self.friction
        if not friction.enabled:
            friction.select(None, None, v)
            self._free, self._held = True, False
        elif min(map(abs, v.tolist())) <= self._stick_velocity:  # a joint may stick
            mass, rhs = self._mass_and_rhs(q, v)
            friction.select(mass, rhs, v)
            v[friction.stuck] = 0.0
            stuck = friction.stuck
            self._free, self._held = not stuck.any(), bool(stuck.all())
            self._stuck_joints = [i for i, held in enumerate(stuck.tolist()) if held]
            self._free_joints = [i for i, held in enumerate(stuck.tolist()) if not held]
        else:
            # StickSlipSolver.select when every joint slips: Coulomb friction opposes v
            np.sign(v, out=friction.direction)
            friction.stuck[:] = False
            friction.holding[:] = 0.0
            self._free, self._held = True, False
        # Coulomb part of the friction, frozen over the substep: tau - Fc sign(v)
        np.multiply(friction.kinetic, friction.direction, out=self._effort_base)
        np.subtract(self._tau, self._effort_base, out=self._effort_base)

    def _place_link_drags(self, q: np.ndarray, moved: bool = True) -> None:
        """Joint efforts of the link drags at ``q`` (:meth:`ArmModel.link_drag_efforts`).

        The drags are held in tunnel axes over a step; their application
        points follow the configuration, so every RK4 stage evaluates them at
        its own ``q`` (a frozen point or a frozen joint-frame force would make
        the integration first order). ``moved`` False: ``q`` is where the
        outputs were last computed, whose Jacobians are kept.
        """
        if not self._dragged:
            self._drag_effort[:] = 0.0
            return
        if moved or (q.tobytes(), self.floor_height) != self._drag_key:
            model, data = self.model, self.data
            pin.computeJointJacobians(model, data, q)
            self._drag_jacobians = (pin.getFrameJacobian(model, data, self._top_id, pin.LOCAL_WORLD_ALIGNED),
                                    pin.getFrameJacobian(model, data, self._drag4_id, pin.LOCAL_WORLD_ALIGNED)[:3],
                                    float(pin.updateFramePlacement(model, data, self._top_id).translation[2]))
            self._drag_key = ()
        jacobian3, jacobian4_linear, top_z = self._drag_jacobians
        # model.drag_efforts with the wrench buffers kept: the link-3 drag acts halfway
        # between the floor and link3_top, straight below it
        floor = self.floor_height
        dz = 0.5 * (max(top_z, floor) + floor) - top_z
        fx, fy = self._drag3_xy
        wrench3 = self._drag3_wrench
        wrench3[3] = -dz * fy
        wrench3[4] = dz * fx
        effort = np.dot(wrench3, jacobian3, out=self._drag_effort)
        effort += np.dot(self._drag4, jacobian4_linear, out=self._drag4_effort)

    def _keep_drag_kinematics(self, q: np.ndarray) -> None:
        """Keep the drag Jacobians at ``q`` for the next step's start."""
        if self._dragged:
            self._drag_key = (q.tobytes(), self.floor_height)

    def _derivative(self, q: np.ndarray, v: np.ndarray, out: np.ndarray, moved: bool = True) -> None:
        """``out = [v, a(q, v)]`` with the frozen friction mode and link drags.

        ``moved`` False: ``q`` is the substep start, where the drags are in place.
        """
        if moved and self._dragged:
            self._place_link_drags(q)
        out[:6] = v
        out[6:] = self._acceleration(q, v)

    def _acceleration(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Joint accelerations with the frozen friction mode (a new or reused array)."""
        if self._held:
            return self._zero6
        effort = self._effort
        np.add(self._effort_base, self._drag_effort, out=effort)
        if self.friction.enabled:
            effort -= np.multiply(self.friction.viscous, v, out=self._viscous)  # - b v; 0 on stuck joints
        stuck, free = self._stuck_joints, self._free_joints
        if self._free or len(stuck) < len(free):
            accel = pin.aba(self.model, self.data, q, v, effort, self._fext)
            if self._free:
                return accel
            # Hold the few stuck joints: add the efforts lam that cancel their accelerations,
            # a = a0 + Minv[:, S] lam with Minv[S, S] lam = -a0[S] (Schur complement of the reduced solve)
            rows = pin.computeMinverse(self.model, self.data, q).tolist()
            a = accel.tolist()
            # only the upper triangle of Minv is promised: element (i, j) is rows[min(i, j)][max(i, j)]
            block = [[rows[min(i, j)][max(i, j)] for j in stuck] for i in stuck]
            holding = _solve_spd(block, [-a[i] for i in stuck])
            for i in range(6):
                a[i] += sum(rows[min(i, j)][max(i, j)] * lam for j, lam in zip(stuck, holding))
        else:
            # Few free joints: the reduced solve M_ff a_f = (effort - h)_f
            mass = pin.crba(self.model, self.data, q).tolist()  # upper triangle
            rhs = (effort - pin.rnea(self.model, self.data, q, v, self._zero6, self._fext)).tolist()
            block = [[mass[min(i, j)][max(i, j)] for j in free] for i in free]
            a = [0.0] * 6
            for i, value in zip(free, _solve_spd(block, [rhs[i] for i in free])):
                a[i] = value
        for i in stuck:
            a[i] = 0.0
        self._held_accel[:] = a
        return self._held_accel

    def _mass_and_rhs(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint-space inertia and ``tau - h(q, v, f_ext)``."""
        mass = pin.crba(self.model, self.data, q)
        mass[self._lower] = mass.T[self._lower]  # crba fills the upper triangle only
        rhs = self._tau + self._drag_effort
        rhs -= pin.rnea(self.model, self.data, q, v, self._zero6, self._fext)
        return mass, rhs

    # --------------------------------------------------------------- outputs
    def _update_outputs(self, store_placed: bool = False) -> None:
        """Accelerations, balance wrench, store pose and velocity at the present state.

        ``store_placed``: the external forces hold the present store wrench.
        """
        q, v = self.q, self.v
        if not store_placed:
            self.arm.store_force(self._store_wrench, self._fext)
        self._prepare_substep(q, v, moved=True)
        self._keep_drag_kinematics(q)
        self.a[:] = self._acceleration(q, v)
        model, data, frame = self.model, self.data, self._balance_id
        pin.forwardKinematics(model, data, q, v, self.a)
        placement = pin.updateFramePlacement(model, data, frame)
        rotation = placement.rotation
        velocity = pin.getFrameVelocity(model, data, frame, pin.LOCAL)
        relative = pin.getFrameAcceleration(model, data, frame, pin.LOCAL).vector
        relative[:3] -= rotation.T @ self._gravity  # a_s - g, balance axes
        inertia = self._store_spatial_inertia()
        wrench = (inertia * pin.Motion(relative) + inertia.vxiv(velocity)).vector
        np.subtract(wrench, self._store_wrench, out=self.balance_wrench)
        self.pose[:3] = placement.translation
        self.pose[3:] = store_attitude_elements(rotation.ravel().tolist())
        self.velocity[:] = pin.getFrameVelocity(model, data, frame, pin.LOCAL_WORLD_ALIGNED).vector
        if self._dragged:  # placed at this q by _prepare_substep
            top = self._drag_jacobians[2]
        else:
            top = float(pin.updateFramePlacement(model, data, self._top_id).translation[2])
        self.link3_length = max(top - self.floor_height, 0.0)

    def _store_spatial_inertia(self) -> pin.Inertia:
        """The arm's store inertia, rebuilt only when the store is replaced."""
        if self.arm.store is not self._store_cached:
            self._store_inertia = self.arm.store_inertia()
            self._store_cached = self.arm.store
        return self._store_inertia

    @property
    def store_pose(self) -> StorePose:
        """Store pose in tunnel axes at the present state."""
        return StorePose.from_vector(self.pose)

    @property
    def joint_margins(self) -> np.ndarray:
        """Normalised joint-limit margins (1 mid-travel, 0 on a limit, < 0 beyond)."""
        q = self.q
        # JointLimits.margins with the limits kept as arrays
        return np.minimum(q - self._limit_lower, self._limit_upper - q) / self._limit_half

    @property
    def joint_margin(self) -> float:
        """Smallest normalised joint-limit margin."""
        return float(self.joint_margins.min())

    @property
    def workspace_margin(self) -> float:
        """Smallest distance (m) of the store point to a workspace face; < 0 outside."""
        x, y, z = self.pose[:3].tolist()
        (x_lo, y_lo, z_lo), (x_hi, y_hi, z_hi) = self.workspace.lower, self.workspace.upper
        # Box.margin without building arrays
        return float(min(x - x_lo, x_hi - x, y - y_lo, y_hi - y, z - z_lo, z_hi - z))

    @property
    def in_workspace(self) -> bool:
        """Store point in the workspace and every joint within its travel."""
        return self.workspace_margin >= 0.0 and self.joint_margin >= 0.0

    @property
    def stuck(self) -> np.ndarray:
        """Joints held by stiction at the present state."""
        return self.friction.stuck.copy()

    # ----------------------------------------------------------- state I/O
    def get_state(self) -> PlantState:
        """Snapshot for rollback (FMI get/set FMU state)."""
        inputs = np.concatenate([self._tau, self._store_wrench, self._drag3, self._drag4])
        return PlantState(tuple(self.q), tuple(self.v), tuple(bool(s) for s in self.friction.stuck),
                          tuple(self.friction.direction), tuple(inputs))

    def set_state(self, state: PlantState) -> None:
        """Restore a snapshot taken by :meth:`get_state`."""
        inputs = np.asarray(state.inputs, dtype=float)
        self.q[:] = state.q
        self.v[:] = state.v
        self.set_inputs(inputs[:6], inputs[6:12], inputs[12:15], inputs[15:18])
        self._update_outputs()
        self.friction.stuck[:] = state.stuck
        self.friction.direction[:] = state.direction

