"""Discrete-time building blocks of the force laws, vectorised over channels.

Every block is advanced once per controller sample of length ``dt`` and
keeps its state in reused arrays; ``reset`` puts it at rest on a value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PidGains", "DiscretePid", "AlphaBetaTracker", "CriticalLowPass"]


@dataclass(frozen=True)
class PidGains:
    """Gains of independent PID channels ``Kp + Ki/s + Kd s``.

    Parameters
    ----------
    kp : tuple of float
        Proportional gains (output unit per input unit).
    ki : tuple of float
        Integral gains (output unit per input unit and second).
    kd : tuple of float
        Derivative gains (output unit per input unit per second).
    """

    kp: tuple[float, ...]
    ki: tuple[float, ...]
    kd: tuple[float, ...]

    def __post_init__(self) -> None:
        if not len(self.kp) == len(self.ki) == len(self.kd):
            raise ValueError("PID gains need the same number of kp, ki and kd values")


class DiscretePid:
    """PID channels discretised with backward differences (the thesis's ``Kp + Ki/s + Kd s``).

    ``u_k = Kp e_k + Ki dt sum(e_0..e_k) + Kd (e_k - e_(k-1)) / dt``; the first
    sample has no derivative term (no kick). With ``derivative_time > 0`` the
    derivative is filtered by ``1 / (1 + derivative_time s)``.

    Parameters
    ----------
    gains : PidGains
        One gain triple per channel.
    dt : float
        Sample time (s).
    derivative_time : float
        Time constant of the derivative filter (s); 0 for the pure derivative.
    """

    def __init__(self, gains: PidGains, dt: float, derivative_time: float = 0.0) -> None:
        if not dt > 0.0:
            raise ValueError(f"sample time must be positive, got {dt} s")
        if derivative_time < 0.0:
            raise ValueError(f"derivative_time must not be negative, got {derivative_time} s")
        self.kp = np.array(gains.kp, dtype=float)
        self.ki = np.array(gains.ki, dtype=float)
        self.kd = np.array(gains.kd, dtype=float)
        self.dt = float(dt)
        self.derivative_time = float(derivative_time)
        self.integral = np.zeros(len(self.kp))
        self.derivative = np.zeros(len(self.kp))
        self._previous = np.zeros(len(self.kp))
        self._started = False

    def reset(self) -> None:
        """Clear the integral and the derivative history."""
        self.integral[:] = 0.0
        self.derivative[:] = 0.0
        self._started = False

    def step(self, error: np.ndarray) -> np.ndarray:
        """Output for the error of this sample.

        Parameters
        ----------
        error
            One value per channel.

        Returns
        -------
        numpy.ndarray
            ``Kp e + I + D`` (a new array).
        """
        error = np.asarray(error, dtype=float)
        self.integral += self.ki * self.dt * error
        if self._started:
            raw = self.kd * (error - self._previous) / self.dt
            if self.derivative_time > 0.0:
                weight = self.dt / (self.derivative_time + self.dt)
                self.derivative += weight * (raw - self.derivative)
            else:
                self.derivative[:] = raw
        self._previous[:] = error
        self._started = True
        return self.kp * error + self.integral + self.derivative


class AlphaBetaTracker:
    """Critically damped alpha-beta tracker: a level and its rate from noisy samples.

    With ``theta = exp(-2 pi bandwidth dt)`` the gains are ``alpha = 1 -
    theta**2`` and ``beta = (1 - theta)**2`` (the discounted-least-squares
    choice): both poles of the error dynamics sit at ``theta``, and a ramp is
    followed without lag.

    Parameters
    ----------
    channels : int
        Number of channels.
    dt : float
        Sample time (s).
    bandwidth_hz : float
        Corner of the tracker (Hz); ``inf`` follows every sample.
    """

    def __init__(self, channels: int, dt: float, bandwidth_hz: float) -> None:
        if not dt > 0.0:
            raise ValueError(f"sample time must be positive, got {dt} s")
        if not bandwidth_hz > 0.0:
            raise ValueError(f"bandwidth must be positive, got {bandwidth_hz} Hz")
        theta = math.exp(-2.0 * math.pi * bandwidth_hz * dt) if math.isfinite(bandwidth_hz) else 0.0
        self.alpha = 1.0 - theta * theta
        self.beta = (1.0 - theta) ** 2
        self.dt = float(dt)
        self.level = np.zeros(channels)
        self.rate = np.zeros(channels)

    def reset(self, level: np.ndarray, rate: np.ndarray | None = None) -> None:
        """Start at ``level`` with ``rate`` (default 0)."""
        self.level[:] = level
        self.rate[:] = 0.0 if rate is None else rate

    def update(self, sample: np.ndarray) -> np.ndarray:
        """Take a sample one ``dt`` after the previous one; returns the level (buffer)."""
        predicted = self.level + self.dt * self.rate
        residual = np.asarray(sample, dtype=float) - predicted
        self.level[:] = predicted + self.alpha * residual
        self.rate += (self.beta / self.dt) * residual
        return self.level

    def predict(self, steps: float = 1.0) -> np.ndarray:
        """Extrapolated level ``steps`` samples after the last update (a new array)."""
        return self.level + (steps * self.dt) * self.rate


class CriticalLowPass:
    """Two equal first-order lags in series: ``1 / (1 + s / (2 pi f))**2``, exact for held samples.

    Parameters
    ----------
    channels : int
        Number of channels.
    dt : float
        Sample time (s).
    corner_hz : float
        Corner frequency of each lag (Hz); ``inf`` passes samples through.
    """

    def __init__(self, channels: int, dt: float, corner_hz: float) -> None:
        if not corner_hz > 0.0:
            raise ValueError(f"corner frequency must be positive, got {corner_hz} Hz")
        self.gain = 1.0 - math.exp(-2.0 * math.pi * corner_hz * dt) if math.isfinite(corner_hz) else 1.0
        self.first = np.zeros(channels)
        self.output = np.zeros(channels)

    def reset(self, value: np.ndarray) -> None:
        """Settle both stages on ``value``."""
        self.first[:] = value
        self.output[:] = value

    def update(self, sample: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """Advance one sample; returns the output (buffer).

        Parameters
        ----------
        sample
            New input per channel.
        mask
            Channels to advance; the others hold their state. Default: all.
        """
        step = self.gain * (np.asarray(sample, dtype=float) - self.first)
        if mask is not None:
            step = np.where(mask, step, 0.0)
        self.first += step
        step = self.gain * (self.first - self.output)
        if mask is not None:
            step = np.where(mask, step, 0.0)
        self.output += step
        return self.output
