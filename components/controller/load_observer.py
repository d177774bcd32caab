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
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_discrete_are

from components.balance.core import BalanceParameters, second_order_zoh

__all__ = ["BalanceLoadObserver"]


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

    Attributes
    ----------
    level, rate, curvature : numpy.ndarray
        Load at the last reading's instant, its rate and (order 3) its
        curvature, in the load convention of the demand ramps (views into the
        state; the curvature is zero for order 2).
    """

    def __init__(self, balance: BalanceParameters, dt: float, substeps: int, bandwidth_hz: float,
                 order: int = 2) -> None:
        if not dt > 0.0 or substeps < 1 or not bandwidth_hz > 0.0 or order not in (2, 3):
            raise ValueError(f"load observer: need dt > 0, substeps >= 1, bandwidth > 0, order 2 or 3; got {dt}, "
                             f"{substeps}, {bandwidth_hz}, {order}")
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.order = int(order)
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
        c = np.zeros((6, size))
        c[:, :6] = calibration
        noise = np.maximum(np.asarray(balance.noise_std, dtype=float), 1e-6)
        # Process noise: white noise on the highest derivative, of the density q that gives an
        # ideal sensor's continuous Kalman filter the bandwidth w: q = w^(2m) r, r = noise^2 dt.
        w = 2.0 * math.pi * bandwidth_hz
        t = self.dt
        q = np.zeros((size, size))
        for k in range(6):
            density = w ** (2 * m) * noise[k] ** 2 * t
            idx = [12 + 6 * d + k for d in range(m)]
            for d in range(m):
                for e in range(m):
                    # covariance of the integrated white noise over one sample (van Loan, closed form)
                    pd, pe = m - 1 - d, m - 1 - e
                    q[idx[d], idx[e]] = density * t ** (pd + pe + 1) / ((pd + pe + 1) * math.factorial(pd)
                                                                     * math.factorial(pe))
        q[:12, :12] = 1e-12 * np.eye(12)  # the bridges follow their model; a trace keeps the Riccati regular
        r = np.diag(noise ** 2)
        p = solve_discrete_are(f.T, c.T, q, r)
        self.gain = p @ c.T @ np.linalg.inv(c @ p @ c.T + r)
        self._f, self._g, self._c = f, g, c
        self._interaction = coupling
        self.state = np.zeros(size)
        self.level = self.state[12:18]
        self.rate = self.state[18:24]
        self.curvature = self.state[24:30] if m == 3 else np.zeros(6)
        self._inertial_prev = np.zeros(6)
        self._input = np.zeros(12)

    def reset(self, reading: np.ndarray, load: np.ndarray) -> None:
        """Start at rest: the bridges settled on ``reading``, the load ``load`` and no rate."""
        self.state[:] = 0.0
        self.state[:6] = self._interaction @ np.asarray(reading, dtype=float)
        self.level[:] = load
        self._inertial_prev[:] = np.asarray(reading, dtype=float) + np.asarray(load, dtype=float)

    def update(self, inertial: np.ndarray, reading: np.ndarray) -> np.ndarray:
        """Advance one sample on the inertial wrench at its end and correct on the reading.

        Parameters
        ----------
        inertial : numpy.ndarray
            The store's inertial wrench at the end of the sample (balance axes).
        reading : numpy.ndarray
            The balance reading at the end of the sample.

        Returns
        -------
        numpy.ndarray
            The load level (buffer).
        """
        self._input[:6] = self._inertial_prev
        self._input[6:] = inertial
        self.state[:] = self._f @ self.state + self._g @ self._input
        self.state += self.gain @ (np.asarray(reading, dtype=float) - self._c @ self.state)
        self._inertial_prev[:] = inertial
        return self.level

    def predict(self, steps: float = 1.0) -> np.ndarray:
        """Extrapolated load ``steps`` samples after the last update (a new array)."""
        s = steps * self.dt
        return self.level + s * self.rate + (0.5 * s * s) * self.curvature

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Snapshot (copies)."""
        return self.state.copy(), self._inertial_prev.copy()

    def set_state(self, state: tuple[np.ndarray, np.ndarray]) -> None:
        """Restore a snapshot of :meth:`get_state`."""
        self.state[:], self._inertial_prev[:] = state
