"""The controller's model of its actuators' effort lag, and the demand that undoes it.

The MSS drives (:mod:`components.actuator.core`) follow their demand through
a first-order lag in their own space: a rod force for the linear actuators
of joints 1, 2 and 5 (joint effort = rod force x moment arm ``dL/dq``), the
joint effort for the others. Over one controller sample ``dt`` with the
demand held the drive effort moves as::

    F_new = d F_old + (1 - d) F_command,        d = exp(-2 pi f dt)

so the demand that makes the delivered effort reach ``target`` after one
sample is ``F_command = (target - d F_old) / (1 - d)`` (dead-beat inversion).
:meth:`ActuatorLagModel.demand_for` blends between no compensation (0) and
that inversion (1). The model ignores the drives' saturations; what they
cut shows up in the disturbance observer of the free-flight law instead.

Set-point interpolation: when the drives are stepped ``substeps`` times per
controller sample and take a demand ramp ``c + r s`` (``s`` the time into the
sample at the middle of a drive step, see :mod:`components.actuator.slave`),
:meth:`ActuatorLagModel.ramp_demand_for` picks the ramp whose lagged effort
meets the needed effort ramp over the first and the last drive step of the
sample (for ``substeps`` 1 it is the dead-beat demand above). A drive takes
its moment arm at the position its step starts from, so the lagged rod force
carried into a later drive step acts through the arm there: with the arm held
at the sample's start the last drive step missed ``d F (arm(q_h) - arm(q_0))``,
a saw-tooth of +0.27 N on Fz at the end of each Case 3 sample.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from components.actuator.geometry import LinearActuatorGeometry

__all__ = ["ActuatorLagModel"]


class ActuatorLagModel:
    """First-order effort lags of the joint actuators, as the controller believes them.

    Parameters
    ----------
    bandwidth_hz : sequence of float
        Corner frequency per joint (Hz); ``inf`` (or 0) for an ideal drive.
    dt : float
        Controller sample time (s).
    geometries : sequence of LinearActuatorGeometry or None
        Rod geometry per joint (None for a direct drive).
    substeps : int
        Drive steps per controller sample (for the demand ramps).
    """

    def __init__(self, bandwidth_hz: Sequence[float], dt: float,
                 geometries: Sequence[LinearActuatorGeometry | None], substeps: int = 1) -> None:
        if len(bandwidth_hz) != len(geometries):
            raise ValueError("one bandwidth and one geometry (or None) per joint")
        if not dt > 0.0:
            raise ValueError(f"sample time must be positive, got {dt} s")
        if substeps < 1:
            raise ValueError(f"substeps must be at least 1, got {substeps}")
        self.decay = np.array([math.exp(-2.0 * math.pi * f * dt) if 0.0 < f < math.inf else 0.0
                               for f in bandwidth_hz])
        self.substeps = int(substeps)
        self.dt = float(dt)
        h = dt / substeps
        self._step_decay = np.array([math.exp(-2.0 * math.pi * f * h) if 0.0 < f < math.inf else 0.0
                                     for f in bandwidth_hz])
        self._mids = (np.arange(substeps) + 0.5) * h
        self._step_gain = 1.0 - self._step_decay
        self._mid_floats = self._mids.tolist()

        self.geometries = tuple(geometries)
        self.drive = np.zeros(len(geometries))
        self._arm = np.ones(len(geometries))
        self._rods = tuple((i, geometry) for i, geometry in enumerate(self.geometries) if geometry is not None)
        self._arm_q: list[float] | None = None  # the positions of the moment arms in `_arm`

    def _arms(self, q: np.ndarray) -> np.ndarray:
        positions = np.asarray(q, dtype=float).tolist()
        if positions != self._arm_q:  # a sample asks twice at the same positions
            arm = self._arm
            for i, geometry in self._rods:
                arm[i] = geometry.moment_arm(positions[i])
            self._arm_q = positions
        return self._arm

    def reset(self, delivered: np.ndarray, q: np.ndarray) -> None:
        """Drives settled on the joint efforts ``delivered`` at joint positions ``q``."""
        self.drive[:] = np.asarray(delivered, dtype=float) / self._arms(q)

    def demand_for(self, target: np.ndarray, q: np.ndarray, compensation: float = 1.0) -> np.ndarray:
        """Joint-effort demand that brings the delivered effort to ``target`` in one sample.

        Parameters
        ----------
        target
            Joint efforts wanted over the next sample (N m; N for the slide).
        q
            Joint positions the drives see over the sample.
        compensation
            0: demand the target itself; 1: dead-beat inversion of the lag.

        Returns
        -------
        numpy.ndarray
            Joint-effort demands (a new array).
        """
        arm = self._arms(q)
        wanted = np.asarray(target, dtype=float) / arm
        inverse = (wanted - self.decay * self.drive) / (1.0 - self.decay)
        return (wanted + compensation * (inverse - wanted)) * arm

    def _step_arms(self, q: np.ndarray, qd: np.ndarray | None, qdd: np.ndarray | None) -> list[np.ndarray]:
        """Moment arms at the start of each drive step, along ``q + qd s + qdd s^2 / 2`` (held at ``q`` without ``qd``)."""
        if qd is None:
            arm = self._arms(q).copy()
            return [arm] * self.substeps
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        qdd = np.zeros_like(qd) if qdd is None else np.asarray(qdd, dtype=float)
        h = self.dt / self.substeps
        arms = []
        for k in range(self.substeps):
            s = k * h
            positions = q + s * qd + 0.5 * s * s * qdd
            arm = np.ones(len(self.geometries))
            for i, geometry in self._rods:
                arm[i] = geometry.moment_arm(float(positions[i]))
            arms.append(arm)
        return arms

    def ramp_demand_for(self, start: np.ndarray, slope: np.ndarray, q: np.ndarray,
                        compensation: float = 1.0, qd: np.ndarray | None = None,
                        qdd: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Demand ramp whose lagged effort follows the effort ramp ``start + slope s`` over a sample.

        The drive steps hold the demand at their middle, and the plant holds
        the effort a drive step ends on over that step; the ramp makes the
        effort meet the need (at the middle of the drive step) over the first
        and the last drive step exactly (every drive step for two per sample).

        Parameters
        ----------
        start, slope
            Needed joint efforts at the start of the sample (N m; N) and their
            rate (N m/s; N/s).
        q
            Joint positions at the start of the sample (rad; m).
        compensation
            0: demand the needed ramp itself; 1: undo the lag.
        qd, qdd
            Joint rates (rad/s; m/s) and accelerations (rad/s^2; m/s^2) over
            the sample, for the moment arms at each drive step's start; None:
            the arms of ``q`` throughout.

        Returns
        -------
        tuple of numpy.ndarray
            Demand at the start of the sample and its rate (joint space, new arrays).
        """
        start = np.asarray(start, dtype=float)
        slope = np.asarray(slope, dtype=float)
        if self.substeps == 1:
            return self.demand_for(start, q, compensation), slope.copy()
        # Dead-beat demands of the first drive step (from the present drive effort) and of the
        # last one (from the target of the one before), in joint space: the drive's command is
        # the demand over the arm of its step, its lagged rod force acts through that arm too.
        mids, decay, gain = self._mid_floats, self._step_decay, self._step_gain
        arms = self._step_arms(q, qd, qdd)
        need_first = start + slope * mids[0]
        need_before_last = start + slope * mids[-2]
        need_last = start + slope * mids[-1]
        first = (need_first - decay * arms[0] * self.drive) / gain
        last = (need_last - decay * arms[-1] * need_before_last / arms[-2]) / gain
        inverse_rate = (last - first) / (mids[-1] - mids[0])
        inverse = first - inverse_rate * mids[0]
        demand = start + compensation * (inverse - start)
        demand_rate = slope + compensation * (inverse_rate - slope)
        return demand, demand_rate

    def advance_ramp(self, demand: np.ndarray, rate: np.ndarray, q: np.ndarray,
                     qd: np.ndarray | None = None, qdd: np.ndarray | None = None) -> np.ndarray:
        """Step the drives over one sample with a demand ramp; returns the mean delivered effort (new array).

        ``q``, ``qd`` and ``qdd`` as in :meth:`ramp_demand_for`.
        """
        demand = np.asarray(demand, dtype=float)
        rate = np.asarray(rate, dtype=float)
        total = np.zeros_like(demand)
        decay, gain, drive = self._step_decay, self._step_gain, self.drive
        for mid, arm in zip(self._mid_floats, self._step_arms(q, qd, qdd)):
            drive[:] = decay * drive + gain * (demand + rate * mid) / arm
            total += drive * arm
        return total / self.substeps

    def advance(self, demand: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Step the drives over one sample with ``demand`` held.

        Returns
        -------
        numpy.ndarray
            The delivered joint efforts at the end of the sample (a new array).
        """
        arm = self._arms(q)
        command = np.asarray(demand, dtype=float) / arm
        self.drive[:] = self.decay * self.drive + (1.0 - self.decay) * command
        return self.drive * arm
