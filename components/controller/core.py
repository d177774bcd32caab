"""Force laws of the MSS controller: the thesis's PID law and the virtual free-flight law.

Both laws run once per controller sample ``dt``. At a sample they read the
joint positions ``q``, rates ``qd`` and the balance wrench ``w`` measured at
the end of the previous sample, and return the joint-effort demands held
over the next one. Wrenches are those of the support on the payload in task
coordinates (:mod:`components.controller.mechanism`).

Thesis law (Chapter IV, Figure 4.1)
    ``tau = RNEA(q, qd, 0) + PID((J^T (w_des - w))_i)``: the Cartesian force
    error is mapped into joint space by the transpose of the Jacobian and fed
    to six independent PIDs (Eq. 4.10, gains of Table 4.7); the computed-torque
    block adds the inverse dynamics of the instantaneous motion, i.e. gravity,
    centrifugal and Coriolis efforts (Section 4.2: "feed-forward compensation
    for the gravity, centrifugal and Coriolis forces"; Section 4.3.2: "the total
    12 joint variables (position and velocity) are used into Corke's RNE
    block"), with the rates obtained by differentiating the joint positions.
    No acceleration term is fed forward.

Free-flight law (this project)
    The store must move as if free: its acceleration must be the one its own
    Newton-Euler equations give under the aerodynamic load ``f`` and the
    desired support wrench ``w_des``. At each sample

    1. the store's spatial acceleration over the last sample follows from the
       arm kinematics with ``qdd = (qd - qd_prev) / dt``; the aerodynamic load
       it met is ``f_raw = I_b (a - g) + v x* I_b v - w`` with the believed
       store inertia ``I_b``;
    2. an alpha-beta tracker filters ``f_raw`` and extrapolates it over the
       next sample (``f_next``);
    3. the free store's acceleration ``a_ref = I_b^-1 (f_next + w_des - v x* I_b v) + g``
       is turned into joint accelerations ``qdd_ref = J^-1 (a_ref - Jdot qd)``;
    4. computed torque: ``tau = RNEA_b(q, qd, qdd_ref; f_next on the store)``,
       minus the believed friction, minus a disturbance estimate; the RNEA
       with the believed store and ``f_next`` gives exactly ``w_des`` at the
       balance when the arm realises ``qdd_ref``;
    5. a disturbance observer compares the joint efforts delivered over the
       last sample with the ones the motion took,
       ``RNEA_b(q, qd, qdd; f_raw) = RNEA_arm(q, qd, qdd) + J^T w``, which does
       not depend on the store mass; what remains beyond the friction model
       (friction error, link drag, actuator saturation) is low-pass filtered
       and subtracted;
    6. the demand undoes the actuators' effort lag
       (:class:`~components.controller.actuator_model.ActuatorLagModel`);
    7. optionally (``drive_substeps`` > 1) the demand is a ramp between the
       efforts needed at the start and at the predicted end of the sample,
       for drives stepped faster than the controller, under the tracked load
       ramped over the sample likewise, and (``extrapolate_acceleration``)
       step 1 uses the acceleration at the instant of the reading;
    8. optionally a prediction of the aerodynamic load from the store's pose
       and velocity (``aero_model``) is met at the states the ramp passes
       through, and the tracker or observer of step 2 estimates only what the
       prediction misses.

    The reference is re-anchored on the measured store state every sample:
    there is no separate virtual trajectory for the arm to track, because a
    position loop converts every tracking error into an interface force, which
    is the very error to be minimised. With a wrong store mass the law still
    converges on the true free flight: ``f_raw`` then carries
    ``(I_b - I_s)(a - g)`` and the fixed point of steps 1-3 is
    ``a = I_s^-1 (f + w_des - ...) + g`` (the contraction factor per sample is
    ``1 - m_s / m_b``); see ``docs/controller.md`` for the stability analysis.

Before ``release_time`` the free-flight law holds the joints where the first
sample found them (PD on the joint positions with the same feedforward); the
thesis law simply follows its desired wrench, which holds the believed weight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from components.plant.friction import FrictionParameters

from .actuator_model import ActuatorLagModel
from .filters import AlphaBetaTracker, CriticalLowPass, DiscretePid, PidGains
from .inertia_identification import inertia_regressor
from .mechanism import Mechanism

__all__ = [
    "LAW_THESIS",
    "LAW_FREE_FLIGHT",
    "TABLE_4_7",
    "TABLE_4_2",
    "WrenchProfile",
    "FreeFlightSettings",
    "ThesisForceLaw",
    "FreeFlightLaw",
    "ForceController",
]

LAW_THESIS = 0
"""``law`` parameter value of the thesis PID law."""

LAW_FREE_FLIGHT = 1
"""``law`` parameter value of the virtual free-flight law."""

TABLE_4_7 = PidGains(
    kp=(4486.0, 6652.0, 1200.0, 902.0, 511.0, 25.0),
    ki=(305.0, 1750.0, 499.0, 532.0, 90.0, 9.0),
    kd=(1534.0, 88.0, 335.0, 1799.0, 45.0, 12.0),
)
"""Thesis Table 4.7, joints 1-6: Kp (N/N), Ki (1/s), Kd (s) on the joint-space force error."""

TABLE_4_2 = PidGains(kp=(536.0, 618.0), ki=(154.0, 13.0), kd=(2153.0, 1005.0))
"""Thesis Table 4.2: the double pendulum's PID gains, joints 1-2."""


@dataclass(frozen=True)
class WrenchProfile:
    """Desired support wrench over time: hold, release, an ejector pulse and an inertial-tare excitation.

    Before ``release_time`` the desired wrench holds the believed weight of
    the payload (thesis Section 4.2: "the desired forces are given equal to the
    weight of the object to hold the model stationary"); from then on it is
    zero, plus the ejector pulse and the excitation moments
    ``excitation_moment[j] cos(2 pi excitation_hz[j] (t - release_time))``
    about the task's angular axes ``j`` (an inertial tare: the store, held
    against its weight by the external desired wrench, rocks about its centre
    of mass while the controller identifies its inertia; a cosine, whose
    rates have no mean, where a sine would turn the store away at a steady
    rate). An external desired wrench (input ``w_des_ext``) is added
    throughout.

    Parameters
    ----------
    release_time : float
        Time of release (s).
    ejector_force : float
        Ejector force (N) along task coordinate ``ejector_axis`` (store body z,
        towards the belly, for the MSS).
    ejector_start, ejector_duration : float
        Start (s) and length (s) of the ejector pulse.
    ejector_axis : int
        0-based task coordinate the ejector acts along.
    excitation_moment : tuple of float
        Amplitudes (N m) of the excitation moments about the last three task
        coordinates (the angular ones of the MSS); empty or zero: none.
    excitation_hz : tuple of float
        Their frequencies (Hz).
    """

    release_time: float = 0.0
    ejector_force: float = 0.0
    ejector_start: float = 0.0
    ejector_duration: float = 0.0
    ejector_axis: int = 2
    excitation_moment: tuple[float, ...] = ()
    excitation_hz: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.ejector_duration < 0.0:
            raise ValueError(f"ejector_duration must not be negative, got {self.ejector_duration} s")
        if len(self.excitation_moment) != len(self.excitation_hz) or len(self.excitation_moment) > 3:
            raise ValueError("excitation_moment and excitation_hz need as many values, at most three")
        if any(a != 0.0 and not f > 0.0 for a, f in zip(self.excitation_moment, self.excitation_hz)):
            raise ValueError(f"excitation_hz must be positive where excitation_moment is not 0, got "
                             f"{list(self.excitation_hz)} Hz")

    def released(self, t: float) -> bool:
        """True from the release time on (with a margin of a nanosecond for grid times)."""
        return t >= self.release_time - 1e-9

    def desired(self, t: float, hold: np.ndarray, external: np.ndarray) -> np.ndarray:
        """Desired support wrench at time ``t``.

        Parameters
        ----------
        t
            Time (s).
        hold
            Support wrench that holds the believed payload weight (task coordinates).
        external
            Externally supplied desired wrench, added (task coordinates).

        Returns
        -------
        numpy.ndarray
            A new array.
        """
        wrench = np.array(external, dtype=float)
        if not self.released(t):
            wrench += hold
        if self.ejector_duration > 0.0 and self.ejector_start - 1e-9 <= t < self.ejector_start + self.ejector_duration - 1e-9:
            wrench[self.ejector_axis] += self.ejector_force
        if self.released(t):
            elapsed = t - self.release_time
            first = wrench.size - len(self.excitation_moment)
            for j, (amplitude, frequency) in enumerate(zip(self.excitation_moment, self.excitation_hz)):
                if amplitude != 0.0:
                    wrench[first + j] += amplitude * math.cos(2.0 * math.pi * frequency * elapsed)
        return wrench


class ThesisForceLaw:
    """Force-error PID law of thesis Chapter IV with RNEA feedforward of gravity and velocity terms.

    Parameters
    ----------
    mechanism : Mechanism
        The believed arm and payload.
    gains : PidGains
        One PID per joint (Table 4.7 for the MSS).
    dt : float
        Sample time (s).
    differentiate_positions : bool
        Feed forward with rates from backward differences of ``q`` (thesis
        Section 4.3.2) instead of the measured ``qd``.
    derivative_time : float
        Filter time constant of the PID derivative (s); 0 as in the thesis.
    computed_torque : bool
        Add the RNEA feedforward (the thesis's forced-motion case (i) runs without it).
    """

    def __init__(self, mechanism: Mechanism, gains: PidGains, dt: float,
                 differentiate_positions: bool = True, derivative_time: float = 0.0,
                 computed_torque: bool = True) -> None:
        if len(gains.kp) != mechanism.n:
            raise ValueError(f"the thesis law needs {mechanism.n} PID gain triples, got {len(gains.kp)}")
        self.mechanism = mechanism
        self.dt = float(dt)
        self.pid = DiscretePid(gains, dt, derivative_time)
        self.differentiate_positions = bool(differentiate_positions)
        self.computed_torque = bool(computed_torque)
        self._q_prev: np.ndarray | None = None
        self._zero = np.zeros(mechanism.n)
        self.joint_error = np.zeros(mechanism.n)

    def get_state(self) -> dict:
        """Snapshot of everything :meth:`step` changes (copies)."""
        pid = self.pid
        return {"integral": pid.integral.copy(), "derivative": pid.derivative.copy(),
                "previous": pid._previous.copy(), "started": pid._started,
                "q_prev": None if self._q_prev is None else self._q_prev.copy()}

    def set_state(self, state: dict) -> None:
        """Restore a snapshot of :meth:`get_state`."""
        pid = self.pid
        pid.integral[:], pid.derivative[:], pid._previous[:] = state["integral"], state["derivative"], state["previous"]
        pid._started = state["started"]
        self._q_prev = None if state["q_prev"] is None else state["q_prev"].copy()

    def step(self, q: np.ndarray, qd: np.ndarray, w: np.ndarray, w_des: np.ndarray, released: bool) -> np.ndarray:
        """Joint-effort demands for the next sample.

        Parameters
        ----------
        q, qd
            Joint positions and rates.
        w
            Measured support wrench (task coordinates).
        w_des
            Desired support wrench (task coordinates).
        released
            Unused: the thesis law only follows ``w_des``.

        Returns
        -------
        numpy.ndarray
            Demands (N m; N for a slide).
        """
        mech = self.mechanism
        rates = qd
        if self.differentiate_positions:
            rates = self._zero if self._q_prev is None else (q - self._q_prev) / self.dt
            self._q_prev = np.array(q, dtype=float)
        mech.update(q, rates, self._zero)
        self.joint_error[:] = mech.jacobian.T @ (np.asarray(w_des, dtype=float) - w)
        feedback = self.pid.step(self.joint_error)
        if not self.computed_torque:
            return feedback
        return mech.inverse_dynamics(q, rates, self._zero, self._zero) + feedback


@dataclass(frozen=True)
class FreeFlightSettings:
    """Tuning of :class:`FreeFlightLaw`.

    Parameters
    ----------
    aero_filter_hz : float
        Bandwidth of the alpha-beta tracker of the aerodynamic load (Hz):
        lower rejects more balance noise, higher follows fast load changes.
    disturbance_filter_hz : float
        Corner of the disturbance observer's low-pass (Hz). Without a sensor
        model keep it below the balance's lowest natural frequency (the
        observer sees the balance wrench).
    hold_hz : float
        Natural frequency of the joint PD that holds the arm before release (Hz).
    friction : FrictionParameters or None
        The believed joint friction (Coulomb and viscous terms are compensated).
    friction_velocity : float
        Rate (rad/s, m/s) over which the Coulomb compensation changes sign.
    actuator_bandwidth_hz : tuple of float
        Believed effort-loop corner per joint (Hz); ``inf`` for an ideal drive.
    lag_compensation : float
        0: no compensation of the actuator lag; 1: dead-beat inversion.
    initial_load : tuple of float or None
        Aerodynamic load on the payload known at the start (task
        coordinates), e.g. the captive balance reading minus the believed
        weight; None for zero (wind off).
    initial_disturbance : tuple of float or None
        Joint-effort disturbance known at the start (N m; N for a slide), e.g.
        the link drag the captive hold revealed; None for zero.
    midpoint : bool
        Compute the efforts for the state predicted at the middle of the next
        sample (and compare the observed motion at the middle of the last one):
        the efforts are held over the sample while the motion they must
        produce changes, and the midpoint halves that hold error.
    rest_velocity : float
        Joints slower than this (rad/s, m/s) at both ends of a sample are at
        rest: the disturbance observer holds their estimate, since a joint held
        by stiction shows whatever friction holds it (learning it would
        integrate the sensor noise until the joint breaks away).
    drive_substeps : int
        Drive (actuator) steps per controller sample. Above 1 the demand is a
        ramp (``demand_rate``) from the efforts needed at the start and at the
        end of the sample, instead of one effort held over it.
    extrapolate_acceleration : bool
        Pair the reading at the end of a sample with the acceleration at that
        instant, extrapolated from the mean accelerations of the last two
        samples, instead of the mean of the last one (whose error is half a
        sample of jerk: for a fast arm the largest error of the load estimate).
    """

    aero_filter_hz: float = 50.0
    disturbance_filter_hz: float = 100.0
    hold_hz: float = 10.0
    friction: FrictionParameters | None = None
    friction_velocity: float = 1e-3
    actuator_bandwidth_hz: tuple[float, ...] = field(default_factory=tuple)
    lag_compensation: float = 1.0
    initial_load: tuple[float, ...] | None = None
    initial_disturbance: tuple[float, ...] | None = None
    rest_velocity: float = 1e-5
    midpoint: bool = True
    drive_substeps: int = 1
    extrapolate_acceleration: bool = False

    def __post_init__(self) -> None:
        problems = []
        for name in ("aero_filter_hz", "disturbance_filter_hz", "hold_hz", "friction_velocity"):
            if not getattr(self, name) > 0.0:
                problems.append(f"{name} must be positive, got {getattr(self, name)}")
        if self.drive_substeps < 1:
            problems.append(f"drive_substeps must be at least 1, got {self.drive_substeps}")
        if not 0.0 <= self.lag_compensation <= 1.0:
            problems.append(f"lag_compensation must lie in [0, 1], got {self.lag_compensation}")
        if problems:
            raise ValueError("free-flight law: " + "; ".join(problems))


class FreeFlightLaw:
    """Virtual free-flight law: the store's free acceleration by computed torque (module docstring).

    Parameters
    ----------
    mechanism : Mechanism
        The believed arm and store.
    settings : FreeFlightSettings
        Tuning.
    dt : float
        Sample time (s).
    actuator_geometries : sequence
        Rod geometry per joint for the lag model (None for direct drives);
        default: all direct.
    sensor_model : object, optional
        The believed sensor dynamics: ``reset(w)`` and ``step(dt, w) -> reading``
        (e.g. a noise-free :class:`components.balance.core.BalanceCore`). The
        inertial wrench passes through it before the reading is subtracted, so
        that the sensor's own response (the store ringing on the balance) does
        not enter the load estimate. None: the sensor reads instantly.
    disturbance_model : object, optional
        Known joint-effort disturbances as a function of the joint positions:
        ``efforts(q) -> array`` (e.g. the link drag,
        :class:`components.controller.link_drag.LinkDragModel`). Compensated
        like the friction model; the disturbance observer learns what it
        misses, and its start value (``initial_disturbance``, which holds the
        modelled disturbance too) is taken net of the model.
    load_observer : BalanceLoadObserver, optional
        Estimates the load together with the sensor's states from the reading
        and the inertial wrench (:mod:`components.controller.load_observer`),
        in place of the tracker fed through ``sensor_model``. With an
        inertia identifier it also estimates the error of the believed
        store's principal moments of inertia, and the law corrects the
        mechanism's store by it every sample
        (:mod:`components.controller.inertia_identification`; the mechanism
        then needs ``rotational_inertia`` and ``set_rotational_inertia``).
    aero_model : object, optional
        A prediction of the aerodynamic load as a function of the joint
        positions and rates, ``load(q, qd) -> array`` in task coordinates
        (e.g. :class:`components.controller.aero_model.AeroLoadModel`). The
        load tracker or observer then estimates the residual, the measured
        load minus the prediction, and the efforts meet the prediction at the
        states the sample's ramp passes through.

    Attributes
    ----------
    load_estimate : numpy.ndarray
        Aerodynamic load predicted for the next sample (task coordinates).
    disturbance : numpy.ndarray
        Filtered joint-effort disturbance beyond the friction model.
    delivered : numpy.ndarray
        Joint efforts the actuator model expects over the next sample.
    """

    def __init__(self, mechanism: Mechanism, settings: FreeFlightSettings, dt: float,
                 actuator_geometries: Sequence | None = None, sensor_model=None,
                 disturbance_model=None, load_observer=None, aero_model=None) -> None:
        n = mechanism.n
        if aero_model is not None and sensor_model is not None and load_observer is None:
            # the tracker compares the sensed inertial wrench with the reading; the prediction would
            # have to be sensed too (Case 3 with both reached 41 N): the observer does it right
            raise ValueError("an aerodynamic prediction with a balance model needs the load observer "
                             "(load_observer > 0), not the tracker")
        self.aero_model = aero_model
        self.sensor_model = sensor_model
        self.disturbance_model = disturbance_model
        self.mechanism = mechanism
        self.settings = settings
        self.dt = float(dt)
        self.aero = AlphaBetaTracker(n, dt, settings.aero_filter_hz)
        initial = np.zeros(n) if settings.initial_load is None else np.asarray(settings.initial_load, dtype=float)
        if initial.shape != (n,):
            raise ValueError(f"initial_load needs {n} values, got {initial.shape}")
        self.aero.reset(initial)
        self.load_observer = load_observer
        self._identifier = None
        if load_observer is not None:
            self.aero = load_observer
            load_observer.level[:] = initial
            self._identifier = load_observer.identifier
        if self._identifier is not None:
            self._inertia_believed = np.array(mechanism.rotational_inertia, dtype=float)
            self._inertia_applied = np.zeros(3)  # the identified error the mechanism's store carries
            self._inertia_bound = 0.5 * np.diag(self._inertia_believed)
            self._regressor = np.zeros((6, 3))
        self.load_estimate = initial.copy()
        self.observer = CriticalLowPass(n, dt, settings.disturbance_filter_hz)
        if settings.initial_disturbance is not None:
            if len(settings.initial_disturbance) != n:
                raise ValueError(f"initial_disturbance needs {n} values, got {len(settings.initial_disturbance)}")
            self.observer.reset(np.asarray(settings.initial_disturbance, dtype=float))
        self.disturbance = self.observer.output
        bandwidths = settings.actuator_bandwidth_hz or (math.inf,) * n
        if len(bandwidths) != n:
            raise ValueError(f"actuator_bandwidth_hz needs {n} values, got {len(bandwidths)}")
        self.lag = ActuatorLagModel(bandwidths, dt, actuator_geometries or (None,) * n, settings.drive_substeps)
        friction = settings.friction
        self._coulomb = np.zeros(n) if friction is None else np.array(friction.kinetic[:n], dtype=float)
        self._viscous = np.zeros(n) if friction is None else np.array(friction.viscous[:n], dtype=float)
        self._friction_velocity = settings.friction_velocity
        omega = 2.0 * math.pi * settings.hold_hz
        self._hold_gains = (omega * omega, 2.0 * omega)
        self.delivered = np.zeros(n)
        self._qd_prev: np.ndarray | None = None
        self._q_prev = np.zeros(n)
        self._q_hold: np.ndarray | None = None
        self._friction_next = np.zeros(n)
        self._zero = np.zeros(n)
        self.qdd_ref = np.zeros(n)
        self.demand_rate = np.zeros(n)
        self._qdd_mean = np.zeros(n)
        self._qdd_mean_valid = False
        self._released_history = [False, False]  # the last two samples: released?
        self._inertial_prev = np.zeros(n)
        self._inertial_valid = False
        self._load_start = np.zeros(n)
        self._load_end = np.zeros(n)
        self._model_read = np.zeros(n)  # predicted load of the last reading (pose one drive step before it)
        # The plant takes a new aerodynamic load at every drive step: the reading at the end of a
        # sample shows the load of its last drive step, the next sample meets on average the load
        # (n + 1) / (2 n) samples later (1 for one drive step per sample). `load_estimate` is that
        # mean; the demand ramps of n > 1 follow the load's change within the sample (`_ramp`).
        substeps = settings.drive_substeps
        self._load_horizon = (substeps + 1) / (2.0 * substeps)

    def reset_actuators(self, delivered: np.ndarray, q: np.ndarray) -> None:
        """Tell the lag model what the actuators settled on at the start."""
        self.lag.reset(delivered, q)
        self.delivered[:] = delivered

    _ARRAYS = ("load_estimate", "delivered", "qdd_ref", "_q_prev", "_friction_next", "demand_rate", "_qdd_mean",
               "_inertial_prev", "_model_read")

    def get_state(self) -> dict:
        """Snapshot of everything :meth:`step` changes (copies)."""
        state = {name: getattr(self, name).copy() for name in self._ARRAYS}
        state.update(
            aero=(self.load_observer.get_state() if self.load_observer is not None else
                  (self.aero.level.copy(), self.aero.rate.copy(), getattr(self.aero, "curvature", self._zero).copy())),
            observer=(self.observer.first.copy(), self.observer.output.copy()),
            drive=self.lag.drive.copy(),
            qd_prev=None if self._qd_prev is None else self._qd_prev.copy(),
            q_hold=None if self._q_hold is None else self._q_hold.copy(),
            sensor=None if self.sensor_model is None else self.sensor_model.get_state(),
            history=(self._qdd_mean_valid, tuple(self._released_history), self._inertial_valid),
        )
        return state

    def set_state(self, state: dict) -> None:
        """Restore a snapshot of :meth:`get_state` (the snapshot stays reusable)."""
        for name in self._ARRAYS:
            getattr(self, name)[:] = state[name]
        if self.load_observer is not None:
            self.load_observer.set_state(state["aero"])
            if self._identifier is not None:
                self._apply_inertia(self._identifier.theta)
        else:
            self.aero.level[:], self.aero.rate[:] = state["aero"][:2]
            if hasattr(self.aero, "curvature"):
                self.aero.curvature[:] = state["aero"][2]
        self.observer.first[:], self.observer.output[:] = state["observer"]
        self.lag.drive[:] = state["drive"]
        self._qd_prev = None if state["qd_prev"] is None else state["qd_prev"].copy()
        self._q_hold = None if state["q_hold"] is None else state["q_hold"].copy()
        if self.sensor_model is not None:
            self.sensor_model.set_state(state["sensor"])
        self._qdd_mean_valid, released, self._inertial_valid = state["history"]
        self._released_history = list(released)

    def friction_effort(self, v: np.ndarray, heading: np.ndarray | None = None) -> np.ndarray:
        """Believed friction effort on the joints at rates ``v`` (opposes the motion).

        ``heading`` (rad/s, m/s), when given, is the rate whose direction the
        Coulomb term takes instead of ``v``'s: that of the motion just after
        the instant, for a joint that leaves rest there.
        """
        v = np.asarray(v, dtype=float)
        sign = np.tanh((v if heading is None else np.asarray(heading, dtype=float)) / self._friction_velocity)
        return -(self._coulomb * sign + self._viscous * v)

    def step(self, q: np.ndarray, qd: np.ndarray, w: np.ndarray, w_des: np.ndarray, released: bool) -> np.ndarray:
        """Joint-effort demands for the next sample (same arguments as :meth:`ThesisForceLaw.step`)."""
        dt = self.dt
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if self._qd_prev is None:
            if self.aero_model is not None:
                # At rest the pose one drive step back is the present one; the tracked load becomes
                # the residual of the prediction.
                self._model_read[:] = self.aero_model.load(q, qd)
                self.aero.level[:] -= self._model_read
            if self.load_observer is not None:
                self.load_observer.reset(w, self.aero.level.copy())
            elif self.sensor_model is not None:
                # Start the model where the sensor is, offset by the known load: both then
                # ring alike and the difference is the load alone.
                self.sensor_model.reset(w + self.aero.level)
                self._inertial_prev[:] = w + self.aero.level
                self._inertial_valid = True
            if self.disturbance_model is not None and self.settings.initial_disturbance is not None:
                # The captive knowledge holds the modelled disturbance too.
                self.observer.reset(self.observer.output - self.disturbance_model.efforts(q))
            self._q_hold = q.copy()
            self._q_prev[:] = q
            self._qd_prev = qd.copy()
        else:
            self._observe(q, qd, w)
        substeps = self.settings.drive_substeps
        if substeps == 1 or self.aero_model is None:  # else the ramp sets it
            self.load_estimate[:] = self.aero.predict(self._load_horizon)
        if self.aero_model is not None and substeps == 1:
            self.load_estimate += self.aero_model.load(q, qd)  # the plant holds the present pose's load
        self._released_history = [self._released_history[1], bool(released)]
        if substeps > 1:
            return self._ramp(q, qd, w_des, released)

        qdd = self._reference(q, qd, w_des, released)
        if self.settings.midpoint:
            q = q + 0.5 * dt * qd + 0.125 * dt * dt * qdd
            qd = qd + 0.5 * dt * qdd
            qdd = self._reference(q, qd, w_des, released)
        self.qdd_ref[:] = qdd
        effort = self.mechanism.inverse_dynamics(q, qd, qdd, self.load_estimate)
        self._friction_next[:] = self.friction_effort(qd if self.settings.midpoint else qd + 0.5 * dt * qdd)
        effort -= self._friction_next + self.disturbance
        if self.disturbance_model is not None:
            effort -= self.disturbance_model.efforts(q if self.settings.midpoint else q + 0.5 * dt * qd)
        demand = self.lag.demand_for(effort, q, self.settings.lag_compensation)
        self.delivered[:] = self.lag.advance(demand, q)
        return demand

    def _ramp(self, q: np.ndarray, qd: np.ndarray, w_des: np.ndarray, released: bool) -> np.ndarray:
        """Demand ramp from the efforts needed at the start and at the predicted end of the sample."""
        dt, mech = self.dt, self.mechanism
        # The wrench at the end of each drive step pairs the state there with the load the plant
        # held over the step, that of the pose at its start: one drive step old, as old as the
        # reading's load is now. The load to meet at t + s is thus the tracked load + rate s, a
        # ramp from the tracker's level to its prediction one sample on. One load held over the
        # whole sample misses the load's change in between: a steady 1-2 N on Fy and Fz in Case 3,
        # where the store turns at up to 10 rad/s and its load changes at up to 2.7 N/ms in
        # balance axes.
        load0, load1 = self._load_start, self._load_end
        load0[:] = self.aero.level
        load1[:] = self.aero.predict(1.0)
        model = self.aero_model
        if model is not None:
            load0 += self._model_read
            residual_end = load1.copy()
        qdd0 = self._reference(q, qd, w_des, released, load0)
        self.qdd_ref[:] = qdd0
        if model is not None:
            # The end of the sample meets the load of the pose one drive step before it.
            s = dt - dt / self.settings.drive_substeps
            half_s2 = 0.5 * s * s
            q_s = q + s * qd + half_s2 * qdd0
            qd_s = qd + s * qdd0
            load1[:] = residual_end + model.load(q_s, qd_s)
        start = mech.inverse_dynamics(q, qd, qdd0, load0)
        # A joint at rest slips from the sample's first instant (kinetic friction against the
        # motion to come), not after its rate has grown past friction_velocity: the Coulomb term
        # takes the direction of the rate half a drive step on. With qd's own direction the
        # compensation ramped from 0 over the first sample after release, 1.2 N on Fy in Case 3.
        heading = qd + (0.5 * dt / self.settings.drive_substeps) * qdd0
        friction0 = self.friction_effort(qd, heading)
        start -= friction0 + self.disturbance
        if self.disturbance_model is not None:
            start -= self.disturbance_model.efforts(q)
        # End state: one Heun step on the reference accelerations.
        q_drift = q + dt * qd
        q1 = q_drift + 0.5 * dt * dt * qdd0
        qd1 = qd + dt * qdd0
        qdd1 = self._reference(q1, qd1, w_des, released, load1)
        if model is not None:
            jerk = (qdd1 - qdd0) / dt
            load1[:] = residual_end + model.load(q_s + s ** 3 / 6.0 * jerk, qd_s + half_s2 * jerk)
            self.load_estimate[:] = load0 + self._load_horizon * (load1 - load0)
        q1 = q_drift + dt * dt * (qdd0 / 3.0 + qdd1 / 6.0)
        qd1 = qd + 0.5 * dt * (qdd0 + qdd1)
        qdd1 = self._reference(q1, qd1, w_des, released, load1)
        end = mech.inverse_dynamics(q1, qd1, qdd1, load1)
        friction1 = self.friction_effort(qd1)
        end -= friction1 + self.disturbance
        if self.disturbance_model is not None:
            end -= self.disturbance_model.efforts(q1)
        self._friction_next[:] = 0.5 * (friction0 + friction1)
        # The drives take their moment arms where each drive step starts, on the reference motion.
        demand, rate = self.lag.ramp_demand_for(start, (end - start) / dt, q, self.settings.lag_compensation,
                                                qd, qdd0)
        self.demand_rate[:] = rate
        self.delivered[:] = self.lag.advance_ramp(demand, rate, q, qd, qdd0)
        return demand

    def _observe(self, q: np.ndarray, qd: np.ndarray, w: np.ndarray) -> None:
        """Aerodynamic load and joint disturbance met over the sample that just ended."""
        mech, dt = self.mechanism, self.dt
        qdd = (qd - self._qd_prev) / dt
        end_qdd = qdd
        same_regime = self._released_history[0] == self._released_history[1]
        if self.settings.extrapolate_acceleration:
            if self._qdd_mean_valid and same_regime:
                end_qdd = 1.5 * qdd - 0.5 * self._qdd_mean
            self._qdd_mean[:] = qdd
            self._qdd_mean_valid = True
        mech.update(q, qd, end_qdd)
        inertial = mech.inertial_wrench()
        model = self._model_read
        model_before = model.copy() if self.aero_model is not None else None
        if self.aero_model is not None:
            # The reading shows the load the plant held over the last drive step: that of the pose
            # one drive step before the reading.
            h = dt / self.settings.drive_substeps
            model[:] = self.aero_model.load(q - h * qd + 0.5 * h * h * end_qdd, qd - h * end_qdd)
        identifier = self._identifier
        if identifier is not None:
            phi = inertia_regressor(mech.velocity[3:], mech.acceleration[3:], self._regressor)
            inertial += phi @ self._inertia_applied  # the believed store's, the observer's input
            # The release steps the acceleration at the sample's start, the inertial wrench with it.
            measured_load = self.load_observer.update(inertial - model, w, phi, not same_regime) + model
            self._apply_inertia(identifier.theta)
        elif self.load_observer is not None:
            measured_load = self.load_observer.update(inertial - model, w) + model
        else:
            if self.sensor_model is not None:
                inertial = self._sense(inertial)
            measured_load = inertial - w
            self.aero.update(measured_load - model)
        # The efforts the sample's motion took, the disturbance observer's input: the RNEA of the
        # sample's mean motion (the middle's state, the mean acceleration) under the mean load the
        # plant held. The plant holds over each drive step the load of its start, so the mean held
        # load is that of (dt - h) / 2 into the sample, while measured_load, paired with the
        # end-of-sample acceleration for the demand ramps, is the load of dt - h. Taken as the
        # mean, it made the observer learn the load's rate times (dt - h) / 2 as a disturbance
        # (Case 3: up to 1.3 N on Fy at the store with ideal drives, no friction and the exact
        # store) and subtract it: an even 0.45 N on Fy and Fz late in Case 3.
        h = dt / self.settings.drive_substeps
        load_rate = self.aero.rate if model_before is None else self.aero.rate + (model - model_before) / dt
        held_load = measured_load - (0.5 * (dt - h)) * load_rate
        if self.settings.midpoint:
            q_taken = 0.5 * (q + self._q_prev)
            effort_taken = mech.inverse_dynamics(q_taken, 0.5 * (qd + self._qd_prev), qdd, held_load)
        else:
            q_taken = q
            effort_taken = mech.inverse_dynamics(q, qd, qdd, held_load)
        residual = effort_taken - self.delivered - self._friction_next
        if self.disturbance_model is not None:
            residual -= self.disturbance_model.efforts(q_taken)
        rest = self.settings.rest_velocity
        moving = (np.abs(qd) > rest) | (np.abs(self._qd_prev) > rest)
        self.observer.update(residual, moving)
        self._q_prev[:] = q
        self._qd_prev[:] = qd

    def _apply_inertia(self, theta: np.ndarray) -> None:
        """Give the mechanism's store the believed inertia minus the identified error ``theta``."""
        bound = self._inertia_bound
        theta = np.clip(theta, -bound, bound)  # a wild early estimate must not make the store weightless
        if np.array_equal(theta, self._inertia_applied):
            return
        self._inertia_applied[:] = theta
        self.mechanism.set_rotational_inertia(self._inertia_believed - np.diag(theta))

    def _sense(self, inertial: np.ndarray) -> np.ndarray:
        """The sensor model's reading of the inertial wrench over the sample that just ended.

        With one drive step per sample the model holds the end value over the
        sample. With more, the sensor is taken to step with the drives, each
        step holding the wrench at its end: the model steps as often, on the
        wrench interpolated between the ends of the last two samples.
        """
        n = self.settings.drive_substeps
        if n == 1 or not self._inertial_valid:
            reading = self.sensor_model.step(self.dt, inertial)
        else:
            previous, step = self._inertial_prev, self.dt / n
            for i in range(1, n + 1):
                reading = self.sensor_model.step(step, previous + (i / n) * (inertial - previous))
        self._inertial_prev[:] = inertial
        self._inertial_valid = True
        return reading

    def _reference(self, q: np.ndarray, qd: np.ndarray, w_des: np.ndarray, released: bool,
                   load: np.ndarray | None = None) -> np.ndarray:
        """Joint accelerations of the free store (after release) or of the hold (before), at ``(q, qd)``."""
        if not released:
            kp, kd = self._hold_gains
            return kp * (self._q_hold - q) - kd * qd
        mech = self.mechanism
        mech.update(q, qd, self._zero)
        target = mech.free_acceleration((self.load_estimate if load is None else load) + w_des)
        return np.linalg.solve(mech.jacobian, target - mech.acceleration)


class ForceController:
    """One controller sample: desired wrench, force error and the selected law's demands.

    Parameters
    ----------
    mechanism : Mechanism
        The believed arm and payload (shared with the law).
    law : ThesisForceLaw or FreeFlightLaw
        The force law.
    profile : WrenchProfile
        Desired-wrench schedule.

    Attributes
    ----------
    demand : numpy.ndarray
        Joint-effort demands for the next sample.
    w_des : numpy.ndarray
        Desired support wrench for the next sample (task coordinates).
    w_err : numpy.ndarray
        Measured minus desired support wrench of the sample just completed.
    """

    def __init__(self, mechanism: Mechanism, law: ThesisForceLaw | FreeFlightLaw, profile: WrenchProfile) -> None:
        n = mechanism.n
        self.mechanism = mechanism
        self.law = law
        self.profile = profile
        self.demand = np.zeros(n)
        self.w_des = np.zeros(n)
        self.w_err = np.zeros(n)
        self._hold: np.ndarray | None = None
        self._started = False

    def get_state(self) -> dict:
        """Snapshot of the controller and its law (copies)."""
        return {"demand": self.demand.copy(), "w_des": self.w_des.copy(), "w_err": self.w_err.copy(),
                "hold": None if self._hold is None else self._hold.copy(), "started": self._started,
                "law": self.law.get_state()}

    def set_state(self, state: dict) -> None:
        """Restore a snapshot of :meth:`get_state`."""
        self.demand[:], self.w_des[:], self.w_err[:] = state["demand"], state["w_des"], state["w_err"]
        self._hold = None if state["hold"] is None else state["hold"].copy()
        self._started = state["started"]
        self.law.set_state(state["law"])

    def step(self, t: float, q: np.ndarray, qd: np.ndarray, w_sensor: np.ndarray,
             w_external: np.ndarray) -> np.ndarray:
        """Run the sample taken at time ``t``.

        Parameters
        ----------
        t
            Sample time (s): the end of the previous sample, the start of the next.
        q, qd
            Joint positions and rates at ``t``.
        w_sensor
            Sensor reading at ``t`` (reflects the previous sample).
        w_external
            Externally supplied desired wrench (task coordinates).

        Returns
        -------
        numpy.ndarray
            The demands (``self.demand``).
        """
        q = np.asarray(q, dtype=float)
        w = self.mechanism.to_task(q, w_sensor)
        if self._hold is None:
            self._hold = self.mechanism.weight_wrench(q)
        if self._started:
            self.w_err[:] = w - self.w_des
        self.w_des[:] = self.profile.desired(t, self._hold, w_external)
        self.demand[:] = self.law.step(q, qd, w, self.w_des, self.profile.released(t))
        self._started = True
        return self.demand
