"""Kalman observer of the aerodynamic load seen through the balance's dynamics.

The balance reads the sting wrench through lightly damped modes (39-320 Hz,
5 % damping, :mod:`components.balance.core`): ``reading = Ccal z``, the
bridges ``z`` second-order responses to ``C (I - f)``, with ``I`` the store's
inertial wrench and ``f`` the aerodynamic load. Subtracting a model's
response to ``I`` from the reading leaves the load filtered by the same
modes, and every change of the load's rate or curvature (the store's
incidence sweeping through the aerodynamic tables) rings them: the ringing
enters the load estimate as if it were load. A tracker fed that difference
and a correction through the modes (an observer that leaves the bridge
states out) multiplies the resonance peak by its gain and diverges.

This observer estimates the bridge states and the load together. Its model
over one controller sample of ``n`` drive steps: the load is a ramp
``f + f' s`` (as the demand ramps of the free-flight law assume), the
inertial wrench is interpolated between the ends of the last two samples,
and the bridges step with the drives, each step holding its end value, as the
balance does in the co-simulation. The gains are the steady-state Kalman
gains of that model with the balance's noise as the measurement noise and
white noise on the load's highest modelled derivative (its rate of change for
``order`` 2, its curvature for 3) of density ``(2 pi bandwidth)**(2 order)``
times the measurement noise's: with an ideal sensor the filter would have
that bandwidth, like :class:`components.controller.filters.AlphaBetaTracker`;
here the modes' dynamics are accounted for instead of read as load.

A balance that averages its conversions (``BalanceParameters.average_over``)
reads the mean of the bridges at the conversions of the window's last
``average_over`` seconds, which must lie within one controller sample: the
model then carries that mean as six more states, a linear function of the
state at the sample's start and of the inertial wrench, and the measurement
noise is that of the mean (the conversions' noise over the square root of
their number).

Given ``inertia_prior`` the observer also identifies the store's rotational
inertia (:mod:`components.controller.inertia_identification`): its inputs
are then the inertial wrench of the believed store and, per sample, the
regressor of the inertia error; ``level``, ``rate`` and ``curvature`` are
corrected for the identified error.
"""
from __future__ import annotations

import math
import pickle
from collections import OrderedDict

import numpy as np
from scipy.linalg import solve_discrete_are

from components.balance.core import BalanceParameters, bridge_step, second_order_zoh
from components.controller.inertia_identification import InertiaIdentifier

__all__ = ["BalanceLoadObserver"]

# Observer designs (the Riccati solution takes milliseconds) by their pickled parameters: the
# controller is built several times with the same balance (previews, then the run).
_DESIGNS: OrderedDict[bytes, tuple[np.ndarray, ...]] = OrderedDict()
_DESIGNS_KEPT = 8


class BalanceLoadObserver:
    """Load level and rate per balance axis from the reading and the inertial wrench.

    Parameters
    ----------
    balance : BalanceParameters
        The believed balance (natural frequencies, damping, interactions,
        calibration, noise standard deviations).
    dt : float
        Controller sample (s).
    substeps : int
        Balance (drive) steps per sample.
    bandwidth_hz : float
        Bandwidth the filter would have with an ideal sensor (Hz).
    order : int
        2: the load's level and rate are estimated; 3: also its curvature.
    inertia_prior : array_like, shape (3,), optional
        Standard deviation (kg m2) of the believed store's principal moments
        of inertia: identify their error (:attr:`identifier`). None: trust them.

    Attributes
    ----------
    level, rate, curvature : numpy.ndarray
        Load at the last reading's instant, its rate and (order 3) its
        curvature, in the load convention of the demand ramps (views into the
        state; the curvature is zero for order 2).
    identifier : InertiaIdentifier or None
        The inertia error's estimate (``theta``), given ``inertia_prior``.
    """

    def __init__(self, balance: BalanceParameters, dt: float, substeps: int, bandwidth_hz: float,
                 order: int = 2, inertia_prior: np.ndarray | None = None) -> None:
        if not dt > 0.0 or substeps < 1 or not bandwidth_hz > 0.0 or order not in (2, 3):
            raise ValueError(f"load observer: need dt > 0, substeps >= 1, bandwidth > 0, order 2 or 3; got {dt}, "
                             f"{substeps}, {bandwidth_hz}, {order}")
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.order = int(order)
        key = pickle.dumps((balance, self.dt, self.substeps, float(bandwidth_hz), self.order))
        design = _DESIGNS.pop(key, None)
        if design is None:
            design = self._design(balance, bandwidth_hz)
        _DESIGNS[key] = design  # the most recent last
        while len(_DESIGNS) > _DESIGNS_KEPT:
            _DESIGNS.popitem(last=False)
        f, g, c, gain, r, coupling, innovation_covariance = design
        self._noise_covariance = r
        self._innovation_covariance = innovation_covariance
        self.gain = gain.copy()
        self._f, self._g, self._c = f, g, c
        self._interaction = coupling
        self.state = np.zeros(f.shape[0])
        self.level = self.state[12:18]
        self.rate = self.state[18:24]
        self.curvature = self.state[24:30] if self.order == 3 else np.zeros(6)
        self._inertial_prev = np.zeros(6)
        self._input = np.zeros(12)
        self.identifier = None
        if inertia_prior is not None:
            # The state above is then the estimate; the filter's own (believed-inertia) state is kept apart.
            self.identifier = InertiaIdentifier(inertia_prior, f.shape[0])
            self._free = np.zeros(f.shape[0])

    def _design(self, balance: BalanceParameters, bandwidth_hz: float) -> tuple[np.ndarray, ...]:
        """Model ``f``, ``g``, ``c``, steady-state Kalman gain, measurement noise covariance, interactions,
        innovation covariance."""
        h = self.dt / self.substeps
        phi, gamma = second_order_zoh(np.asarray(balance.wn, dtype=float), np.asarray(balance.zeta, dtype=float), h)
        # Bridge state (12: positions, rates), as BalanceCore stores it.
        a = np.zeros((12, 12))
        b = np.zeros((12, 6))
        channels = np.arange(6)
        a[channels, channels] = phi[:, 0, 0]
        a[channels, channels + 6] = phi[:, 0, 1]
        a[channels + 6, channels] = phi[:, 1, 0]
        a[channels + 6, channels + 6] = phi[:, 1, 1]
        coupling = np.asarray(balance.interaction, dtype=float)
        b[:6] = gamma[:, 0, None] * coupling
        b[6:] = gamma[:, 1, None] * coupling
        # One sample: x = (bridges 12, load and its derivatives 6 each); known input (I_prev, I).
        m, n = self.order, self.substeps
        size = 12 + 6 * m
        f = np.zeros((size, size))
        g = np.zeros((size, 12))
        f[:12, :12] = np.linalg.matrix_power(a, n)
        for i in range(1, n + 1):
            weight = np.linalg.matrix_power(a, n - i) @ b
            elapsed = i * h
            for d in range(m):  # the load at the end of drive step i: sum of f^(d) elapsed^d / d!
                f[:12, 12 + 6 * d:18 + 6 * d] -= weight * (elapsed ** d / math.factorial(d))
            g[:12, :6] += weight * (1.0 - i / n)
            g[:12, 6:] += weight * (i / n)
        for d in range(m):
            for e in range(d, m):
                f[12 + 6 * d:18 + 6 * d, 12 + 6 * e:18 + 6 * e] = np.eye(6) * self.dt ** (e - d) / math.factorial(e - d)
        calibration = np.asarray(balance.calibration, dtype=float) if balance.apply_calibration else np.eye(6)
        noise = np.maximum(np.asarray(balance.noise_std, dtype=float), 1e-6)
        averaged = balance.average_over > 0.0
        if averaged:
            f, g = self._averaging_model(balance, f, g, m)
            noise = noise / math.sqrt(balance.readings_averaged)
        bridges_size = size
        size = f.shape[0]
        c = np.zeros((6, size))
        c[:, bridges_size:] = calibration if averaged else 0.0
        if not averaged:
            c[:, :6] = calibration
        # Process noise: white noise on the highest derivative, of the density q that gives an
        # ideal sensor's continuous Kalman filter the bandwidth w: q = w^(2m) r, r = noise^2 dt.
        w = 2.0 * math.pi * bandwidth_hz
        t = self.dt
        q = np.zeros((bridges_size, bridges_size))
        for k in range(6):
            density = w ** (2 * m) * noise[k] ** 2 * t
            idx = [12 + 6 * d + k for d in range(m)]
            for d in range(m):
                for e in range(m):
                    # covariance of the integrated white noise over one sample (van Loan, closed form)
                    pd, pe = m - 1 - d, m - 1 - e
                    q[idx[d], idx[e]] = density * t ** (pd + pe + 1) / ((pd + pe + 1) * math.factorial(pd)
                                                                     * math.factorial(pe))
        q = np.pad(q, (0, size - bridges_size))
        q[:12, :12] = 1e-12 * np.eye(12)  # the bridges follow their model; a trace keeps the Riccati regular
        q[bridges_size:, bridges_size:] = 1e-12 * np.eye(size - bridges_size)
        r = np.diag(noise ** 2)
        p = solve_discrete_are(f.T, c.T, q, r)
        gain = p @ c.T @ np.linalg.inv(c @ p @ c.T + r)
        design = (f, g, c, gain, r, coupling.copy(), c @ p @ c.T + r)
        for array in design:  # shared by the observers of the same design
            array.setflags(write=False)
        return design

    def _averaging_model(self, balance: BalanceParameters, f: np.ndarray, g: np.ndarray,
                         m: int) -> tuple[np.ndarray, np.ndarray]:
        """``f``, ``g`` extended by the mean of the bridges over the averaging window.

        The sample is rebuilt conversion by conversion: within drive step ``i`` the
        bridges see the load and the inertial wrench at its end, as in ``f`` and ``g``.
        """
        n, h = self.substeps, self.dt / self.substeps
        per_step = balance.readings_per_step(h)
        window = balance.readings_averaged
        if window > n * per_step:
            raise ValueError(f"load observer: the balance averages over {balance.average_over} s, longer than "
                             f"the sample {self.dt} s")
        a, b = bridge_step(balance, h / per_step)
        size = f.shape[0]
        state = np.zeros((12, size))  # bridges per unit state at the sample's start
        state[:, :12] = np.eye(12)
        known = np.zeros((12, 12))  # bridges per unit known input (I_prev, I)
        mean_state, mean_known = np.zeros((6, size)), np.zeros((6, 12))
        load = np.zeros((6, size))
        inertial = np.zeros((6, 12))
        conversion = 0
        for i in range(1, n + 1):
            load[:] = 0.0
            for d in range(m):
                load[:, 12 + 6 * d:18 + 6 * d] = np.eye(6) * ((i * h) ** d / math.factorial(d))
            inertial[:, :6] = np.eye(6) * (1.0 - i / n)
            inertial[:, 6:] = np.eye(6) * (i / n)
            for _ in range(per_step):
                state = a @ state - b @ load
                known = a @ known + b @ inertial
                conversion += 1
                if conversion > n * per_step - window:
                    mean_state += state[:6] / window
                    mean_known += known[:6] / window
        extended_f = np.zeros((size + 6, size + 6))
        extended_f[:size, :size] = f
        extended_f[size:, :size] = mean_state
        extended_g = np.zeros((size + 6, 12))
        extended_g[:size] = g
        extended_g[size:] = mean_known
        return extended_f, extended_g

    def reset(self, reading: np.ndarray, load: np.ndarray) -> None:
        """Start at rest: the bridges settled on ``reading``, the load ``load`` and no rate."""
        self.state[:] = 0.0
        self.state[:6] = self._interaction @ np.asarray(reading, dtype=float)
        if self.state.size > 12 + 6 * self.order:  # the bridges' mean over the averaging window
            self.state[12 + 6 * self.order:] = self.state[:6]
        self.level[:] = load
        self._inertial_prev[:] = np.asarray(reading, dtype=float) + np.asarray(load, dtype=float)
        if self.identifier is not None:
            self.identifier.reset()
            self._free[:] = self.state

    def update(self, inertial: np.ndarray, reading: np.ndarray, regressor: np.ndarray | None = None,
               jump: bool = False) -> np.ndarray:
        """Advance one sample on the inertial wrench at its end and correct on the reading.

        Parameters
        ----------
        inertial : numpy.ndarray
            The store's inertial wrench at the end of the sample (balance axes);
            with an :attr:`identifier`, that of the store with the believed inertia.
        reading : numpy.ndarray
            The balance reading at the end of the sample.
        regressor : numpy.ndarray, shape (6, 3), optional
            With an :attr:`identifier`: the inertia error's regressor at the
            sample's end (:func:`~components.controller.inertia_identification.inertia_regressor`);
            None counts as the store at rest.
        jump : bool
            The motion changed at the sample's start (the release): the
            inertial wrench (and regressor) held at their end values over the
            sample, not interpolated from the last sample's end.

        Returns
        -------
        numpy.ndarray
            The load level (buffer).
        """
        self._input[:6] = inertial if jump else self._inertial_prev
        self._input[6:] = inertial
        identifier = self.identifier
        state = self.state if identifier is None else self._free
        state[:] = self._f @ state + self._g @ self._input
        innovation = np.asarray(reading, dtype=float) - self._c @ state
        state += self.gain @ innovation
        self._inertial_prev[:] = inertial
        if identifier is not None:
            phi = np.zeros((6, 3)) if regressor is None else regressor
            identifier.update(self._f, self._g, self._c, self.gain, self._innovation_covariance, phi, innovation,
                              jump)
            self.state[:] = state + identifier.sensitivity @ identifier.theta
        return self.level

    def predict(self, steps: float = 1.0) -> np.ndarray:
        """Extrapolated load ``steps`` samples after the last update (a new array)."""
        s = steps * self.dt
        return self.level + s * self.rate + (0.5 * s * s) * self.curvature

    def get_state(self) -> tuple:
        """Snapshot (copies)."""
        if self.identifier is None:
            return self.state.copy(), self._inertial_prev.copy()
        return self.state.copy(), self._inertial_prev.copy(), self._free.copy(), self.identifier.get_state()

    def set_state(self, state: tuple) -> None:
        """Restore a snapshot of :meth:`get_state`."""
        self.state[:], self._inertial_prev[:] = state[:2]
        if self.identifier is not None:
            self._free[:] = state[2]
            self.identifier.set_state(state[3])
