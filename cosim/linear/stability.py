"""Stability verdicts from poles, in continuous and discrete time.

Besides the verdict, the fastest-growing (or slowest-decaying) pole is
described by its rate and frequency, and :meth:`Verdict.growth` turns the
rate into a factor over a duration.  That is what decides, for a
linearisation at one instant of a moving operating point, whether an
"unstable" mode matters: a mode that grows by a few percent over the rest
of the run is slower than the model's own drift, one that grows a
hundredfold is not.  ``marginal_rate`` lets the user say how slow a growth
counts as marginal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Verdict", "discrete_verdict", "continuous_verdict", "MARGINAL_TOL"]

MARGINAL_TOL = 1e-7
"""Poles within this distance of the stability boundary (relative, or 1/s
times the largest pole magnitude) are called marginal."""


@dataclass(frozen=True)
class Verdict:
    """Whether a linear system is stable.

    Attributes
    ----------
    status : str
        ``"stable"``, ``"marginal"`` (a pole on the boundary, e.g. an
        integrator, or growing no faster than ``marginal_rate``) or
        ``"unstable"``.
    spectral_radius : float or None
        Largest pole magnitude ``|z|`` (discrete time).
    max_real : float or None
        Largest real part of the poles, 1/s (continuous time; for a discrete
        system the equivalent ``ln|z| / dt``).
    dt : float or None
        Sampling period of the poles, s (``None`` in continuous time).
    frequency : float
        Frequency of the pole that sets ``max_real``, Hz (0 for a real pole).
    marginal_rate : float
        Growth rate up to which a pole counted as marginal, 1/s.
    """

    status: str
    spectral_radius: float | None
    max_real: float | None
    dt: float | None = None
    frequency: float = 0.0
    marginal_rate: float = 0.0

    @property
    def stable(self) -> bool:
        """``True`` only for asymptotic stability."""
        return self.status == "stable"

    def growth(self, duration: float) -> float:
        """Factor by which the fastest mode grows (below 1: decays) over ``duration`` seconds."""
        if self.max_real is None or self.max_real == -math.inf:
            return 0.0
        return math.exp(min(self.max_real * duration, 700.0))

    def __str__(self) -> str:
        at = f" at {self.frequency:.3g} Hz" if self.frequency > 0 else ""
        tol = f", marginal up to {self.marginal_rate:g} 1/s" if self.marginal_rate > 0 else ""
        if self.dt is None:
            return f"{self.status} (max Re(s) = {self.max_real:.6g} 1/s{at}{tol})"
        return (f"{self.status} (max |z| = {self.spectral_radius:.6g}{at} at dt = {self.dt:g} s, "
                f"equivalent max Re(s) = {self.max_real:.6g} 1/s{tol})")

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {"status": self.status, "spectral_radius": self.spectral_radius, "max_real": self.max_real,
                "dt": self.dt, "frequency_hz": self.frequency, "marginal_rate": self.marginal_rate}


def _status(rate: float, tol: float, marginal_rate: float) -> str:
    if rate > max(tol, marginal_rate):
        return "unstable"
    return "marginal" if rate >= -tol else "stable"


def _check_rate(marginal_rate: float) -> float:
    if not (marginal_rate >= 0.0 and math.isfinite(marginal_rate)):
        raise ValueError(f"marginal_rate must be a finite rate >= 0 (1/s), not {marginal_rate}")
    return float(marginal_rate)


def discrete_verdict(poles: np.ndarray, dt: float, marginal_rate: float = 0.0) -> Verdict:
    """Verdict for the poles ``z`` of a system sampled at ``dt`` seconds.

    Parameters
    ----------
    poles : array_like
        Poles ``z``.
    dt : float
        Sampling period, s.
    marginal_rate : float
        Poles growing no faster than this (``ln|z| / dt``, 1/s) are marginal.
    """
    marginal_rate = _check_rate(marginal_rate)
    poles = np.asarray(poles)
    if poles.size == 0:
        return Verdict("stable", 0.0, -math.inf, dt, marginal_rate=marginal_rate)
    k = int(np.argmax(np.abs(poles)))
    rho = float(abs(poles[k]))
    max_real = math.log(rho) / dt if rho > 0 else -math.inf
    frequency = abs(float(np.angle(poles[k]))) / (2.0 * math.pi * dt)
    # |z| within MARGINAL_TOL of 1 is the boundary; that is ln(1 + tol) / dt as a rate
    status = _status(max_real, math.log1p(MARGINAL_TOL) / dt, marginal_rate) if rho > 0 else "stable"
    return Verdict(status, rho, max_real, dt, frequency, marginal_rate)


def continuous_verdict(poles: np.ndarray, marginal_rate: float = 0.0) -> Verdict:
    """Verdict for the poles ``s`` (1/s) of a continuous-time system.

    Parameters
    ----------
    poles : array_like
        Poles ``s``, 1/s.
    marginal_rate : float
        Poles with a real part up to this (1/s) are marginal.
    """
    marginal_rate = _check_rate(marginal_rate)
    poles = np.asarray(poles)
    if poles.size == 0:
        return Verdict("stable", None, -math.inf, marginal_rate=marginal_rate)
    k = int(np.argmax(poles.real))
    max_real = float(poles.real[k])
    tol = MARGINAL_TOL * max(1.0, float(np.max(np.abs(poles))))
    return Verdict(_status(max_real, tol, marginal_rate), None, max_real, None,
                   abs(float(poles.imag[k])) / (2.0 * math.pi), marginal_rate)
