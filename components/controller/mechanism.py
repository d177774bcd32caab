"""What a force controller believes about its arm and payload: the MSS adapter.

A force law works in *task coordinates*: one coordinate per joint, in which
the payload's velocity, its acceleration and the wrench the sensor reads are
written. For the MSS they are the six spatial components of the balance frame
in balance axes (linear first, then angular; Pinocchio's ``LOCAL`` frame
quantities), so the task wrench is the balance reading itself. The laws of
:mod:`components.controller.core` need nothing else than the methods of
:class:`Mechanism`; :class:`MssMechanism` implements them with Pinocchio on
:class:`components.plant.model.ArmModel`, carrying the store mass the
controller *believes*, and the double pendulum of thesis Section 4.2 has its
own (:mod:`components.pendulum.mechanism`).

Sign convention: the sensor wrench is the wrench the support (sting,
effector) exerts on the payload, as measured by the balance. With the
payload's spatial inertia ``I``, spatial velocity ``v`` and acceleration
``a`` in task coordinates, gravity ``g`` and the other loads on the payload
``f`` (aerodynamics, ejector)::

    w_sensor = I (a - g) + v x* I v - f          (Newton-Euler of the payload)

:meth:`Mechanism.inertial_wrench` is the first two terms, the sensor reading
the present motion needs with no other load.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import pinocchio as pin

from components.plant.model import ArmModel

__all__ = ["Mechanism", "MssMechanism"]


class Mechanism(Protocol):
    """The arm-and-payload model a force law uses (all arrays are reused buffers).

    Attributes
    ----------
    n : int
        Number of joints, equal to the number of task coordinates.
    jacobian : numpy.ndarray
        ``(n, n)``: task velocity per joint rate, at the last :meth:`update`.
    velocity, acceleration : numpy.ndarray
        ``(n,)``: payload velocity and acceleration in task coordinates at the
        last :meth:`update`.
    """

    n: int
    jacobian: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        """Payload kinematics and Jacobian at joint positions, rates and accelerations."""

    def inertial_wrench(self) -> np.ndarray:
        """Sensor wrench the present payload motion needs with no other load (task coordinates)."""

    def free_acceleration(self, load: np.ndarray) -> np.ndarray:
        """Payload acceleration at the present velocity under ``load`` and gravity (task coordinates)."""

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, load: np.ndarray) -> np.ndarray:
        """Joint efforts for ``qdd`` at ``(q, qd)`` with ``load`` acting on the payload, gravity included."""

    def to_task(self, q: np.ndarray, sensor: np.ndarray) -> np.ndarray:
        """Task-coordinate wrench of a sensor reading taken at joint positions ``q``."""

    def weight_wrench(self, q: np.ndarray) -> np.ndarray:
        """Sensor reading that holds the payload at rest against gravity (task coordinates)."""


class MssMechanism:
    """The MSS arm with the store the controller believes in, in balance-frame task coordinates.

    Parameters
    ----------
    arm : ArmModel
        Arm and believed store (e.g. ``ArmModel(...).with_store(store.scaled_mass(1.1))``).

    Examples
    --------
    >>> from components.plant.kinematics import inverse_kinematics
    >>> mech = MssMechanism(ArmModel())
    >>> q = inverse_kinematics(mech.arm, (2.2, 2.0, 0.75, -0.349, 0.524, 0.0))
    >>> mech.update(q, np.zeros(6), np.zeros(6))
    >>> float(np.linalg.norm(mech.inertial_wrench()[:3]))   # at rest: the 5 kg store's weight (N)
    49.05
    """

    n = 6

    def __init__(self, arm: ArmModel) -> None:
        self.arm = arm
        # Its own copy: set_rotational_inertia changes body 6 for this belief only, not the arm's
        # (whose dynamics others may use).
        self.model = arm.model.copy()
        self.data = self.model.createData()
        self._frame = arm.frame_ids["balance"]
        self._balance_in_joint6 = arm.balance_in_joint6
        self._inertia = arm.store_inertia()
        self._body6_without_store = self.model.inertias[6] - self._balance_in_joint6.act(self._inertia)
        self._inertia_matrix = self._inertia.matrix()
        self._inertia_inverse = np.linalg.inv(self._inertia_matrix)
        self._gravity_world = self.model.gravity.linear.copy()
        self._fext = pin.StdVec_Force()
        self._fext.extend(pin.Force.Zero() for _ in range(self.model.njoints))
        self.jacobian = np.zeros((6, 6))
        self.velocity = np.zeros(6)
        self.acceleration = np.zeros(6)
        self.rotation = np.eye(3)
        self.position = np.zeros(3)
        self._gravity_local_vector = np.zeros(6)  # of `_gravity_local`
        self._gravity_local = pin.Motion.Zero()
        self._velocity = pin.Motion.Zero()
        self._acceleration = pin.Motion.Zero()

    @property
    def store_mass(self) -> float:
        """Believed store mass (kg)."""
        return float(self.arm.store.mass)

    @property
    def rotational_inertia(self) -> np.ndarray:
        """The believed store's inertia tensor about its centre of mass, balance axes (kg m2, a copy)."""
        return self._inertia.inertia.copy()

    def set_rotational_inertia(self, inertia: np.ndarray) -> None:
        """Replace the believed store's inertia about its centre of mass (its mass and centre stay).

        Parameters
        ----------
        inertia : numpy.ndarray, shape (3, 3)
            Inertia tensor about the centre of mass, balance axes (kg m2).
        """
        store = self.arm.store
        self._inertia = pin.Inertia(store.mass, np.asarray(store.com, dtype=float), np.asarray(inertia, dtype=float))
        self._inertia_matrix = self._inertia.matrix()
        self._inertia_inverse = np.linalg.inv(self._inertia_matrix)
        # body 6 = the arm's link 6 and sting + the store: the RNEA of inverse_dynamics reads it
        self.model.inertias[6] = self._body6_without_store + self._balance_in_joint6.act(self._inertia)

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        """Balance-frame placement, velocity, acceleration and Jacobian at ``(q, qd, qdd)``.

        Parameters
        ----------
        q, qd, qdd
            Joint positions (rad, m), rates (rad/s, m/s), accelerations (rad/s2, m/s2).
        """
        model, data, frame = self.model, self.data, self._frame
        pin.forwardKinematics(model, data, q, qd, qdd)
        placement = pin.updateFramePlacement(model, data, frame)
        rotation = placement.rotation
        self.rotation[:] = rotation
        self.position[:] = placement.translation
        velocity = self._velocity = pin.getFrameVelocity(model, data, frame, pin.LOCAL)
        acceleration = self._acceleration = pin.getFrameAcceleration(model, data, frame, pin.LOCAL)
        self.velocity[:] = velocity.vector
        self.acceleration[:] = acceleration.vector
        # the joint placements of the forward kinematics above: no second pass over the joints
        pin.computeJointJacobians(model, data)
        self.jacobian[:] = pin.getFrameJacobian(model, data, frame, pin.LOCAL)
        gravity = self._gravity_local_vector
        gravity[:3] = rotation.T @ self._gravity_world
        self._gravity_local = pin.Motion(gravity)

    def inertial_wrench(self) -> np.ndarray:
        """``I (a - g) + v x* I v`` of the believed store in balance axes (N, N m)."""
        inertia, v = self._inertia, self._velocity
        wrench = inertia * (self._acceleration - self._gravity_local) + v.cross(inertia * v)
        return wrench.vector

    def free_acceleration(self, load: np.ndarray) -> np.ndarray:
        """Spatial acceleration of the free believed store under ``load`` (balance axes) and gravity.

        Parameters
        ----------
        load
            Wrench on the store other than gravity (N, N m), balance axes at the balance centre.

        Returns
        -------
        numpy.ndarray
            ``I^-1 (load - v x* I v) + g`` (m/s2, rad/s2), spatial, balance axes.
        """
        v = self._velocity
        bias = v.cross(self._inertia * v).vector
        return self._inertia_inverse @ (np.asarray(load, dtype=float) - bias) + self._gravity_local_vector

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, load: np.ndarray) -> np.ndarray:
        """RNEA of the arm with the believed store, ``load`` acting on the store (balance axes).

        Returns
        -------
        numpy.ndarray
            Joint efforts (N m; N for joint 3), gravity included, friction excluded.
        """
        self._fext[6] = self._balance_in_joint6.act(pin.Force(np.asarray(load, dtype=float)))
        return pin.rnea(self.model, self.data, q, qd, qdd, self._fext).copy()

    def to_task(self, q: np.ndarray, sensor: np.ndarray) -> np.ndarray:
        """The balance reading is already in task coordinates (balance axes)."""
        return np.asarray(sensor, dtype=float)

    def weight_wrench(self, q: np.ndarray) -> np.ndarray:
        """Balance reading that holds the believed store at rest: ``-I g`` in balance axes."""
        rotation = self.arm.frame_placement(q, "balance").rotation
        gravity = pin.Motion(rotation.T @ self._gravity_world, np.zeros(3))
        return -(self._inertia * gravity).vector
