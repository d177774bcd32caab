"""The store's rotational inertia identified in flight, beside the balance load observer.

A wind-off tare weighs the store, so the controller knows its mass, but not
its rotational inertia: that stays the believed one (10 % high in the
realistic cases). At release the free-flight law then commands the angular
acceleration ``I_b^-1 M`` instead of ``I_s^-1 M`` and the balance carries the
difference, 10 % of the captive moment, until the load estimate has absorbed
it (several samples at the observer's bandwidth, ringing the balance's moment
modes on the way: Fz 0.82 N at 8 ms in Case 3).

The error is a constant parameter seen through a known regressor. With the
store's centre of mass at the balance centre (as the controller believes
it) and ``theta`` the believed minus the true principal moments of inertia
about the centre of mass, balance axes, the store's true inertial wrench is
the believed one minus ``Phi theta`` with::

    Phi[:, j] = (0, 0, 0, alpha_j e_j + omega_j (omega x e_j))

(``omega``, ``alpha``: the store's angular velocity and acceleration). It
enters the load observer's model like the inertial wrench itself, which
makes ``theta`` a bias of a linear filter: Friedland's separate-bias
estimator (two-stage Kalman filter) runs the observer unchanged on the
believed inertia, a recursive least-squares estimate of ``theta`` on that
filter's innovations through their sensitivity ``U`` to ``theta``, and
corrects the observer's state by ``V theta`` (``V`` the sensitivity after
the correction). Since ``theta`` is constant it has no process noise: the
estimate converges and stays, and it learns only while the store turns
(``Phi`` is zero at rest). Before release the load is known (the captive
reading), and a jump of the residual when the angular acceleration jumps is
the inertia's, not a jump of the aerodynamic load, whose model (a ramp of
bounded rate) does not allow one.

Reference: B. Friedland, "Treatment of bias in recursive filtering", IEEE
Transactions on Automatic Control 14(4), 1969, 359-367.
"""

from __future__ import annotations

import numpy as np

__all__ = ["inertia_regressor", "InertiaIdentifier"]


def inertia_regressor(omega: np.ndarray, alpha: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Inertial wrench per unit principal moment of inertia about the centre of mass.

    Parameters
    ----------
    omega, alpha : numpy.ndarray, shape (3,)
        Angular velocity (rad/s) and acceleration (rad/s2) of the store,
        balance axes.
    out : numpy.ndarray, shape (6, 3), optional
        Buffer to fill.

    Returns
    -------
    numpy.ndarray, shape (6, 3)
        Column ``j``: the wrench (N, N m per kg m2) ``(0, alpha_j e_j + omega x (omega_j e_j))``
        at the centre of mass, in balance axes.
    """
    phi = np.zeros((6, 3)) if out is None else out
    wx, wy, wz = (float(x) for x in omega)
    ax, ay, az = (float(x) for x in alpha)
    phi[:3] = 0.0
    # omega x e_j omega_j: e_x -> (0, wz, -wy) wx; e_y -> (-wz, 0, wx) wy; e_z -> (wy, -wx, 0) wz
    phi[3:] = ((ax, -wz * wy, wy * wz),
               (wz * wx, ay, -wx * wz),
               (-wy * wx, wx * wy, az))
    return phi


class InertiaIdentifier:
    """Recursive estimate of the believed-minus-true principal moments of inertia.

    Parameters
    ----------
    prior_std : array_like, shape (3,)
        Standard deviation of the inertia error before any motion (kg m2), per
        principal axis of the believed store (balance axes).
    state_size : int
        Size of the load observer's state.

    Attributes
    ----------
    theta : numpy.ndarray, shape (3,)
        Estimated believed-minus-true moments of inertia (kg m2).
    covariance : numpy.ndarray, shape (3, 3)
        Covariance of ``theta`` (kg2 m4).
    sensitivity : numpy.ndarray, shape (state_size, 3)
        ``V``: the observer state's sensitivity to ``theta`` after the last
        correction; the observer's estimate is its own state plus ``V theta``.
    """

    def __init__(self, prior_std: np.ndarray, state_size: int) -> None:
        prior_std = np.asarray(prior_std, dtype=float)
        if prior_std.shape != (3,) or not (prior_std > 0.0).all():
            raise ValueError(f"inertia identification: need three positive prior deviations, got {prior_std}")
        self._prior = np.diag(prior_std ** 2)
        self.theta = np.zeros(3)
        self.covariance = self._prior.copy()
        self.sensitivity = np.zeros((int(state_size), 3))
        self._phi_prev = np.zeros((6, 3))

    def reset(self) -> None:
        """Back to the prior: no estimate, no sensitivity (the store at rest)."""
        self.theta[:] = 0.0
        self.covariance[:] = self._prior
        self.sensitivity[:] = 0.0
        self._phi_prev[:] = 0.0

    def update(self, f: np.ndarray, g: np.ndarray, c: np.ndarray, gain: np.ndarray,
               innovation_covariance: np.ndarray, phi: np.ndarray, innovation: np.ndarray,
               jump: bool = False) -> None:
        """One sample: propagate the sensitivity, correct ``theta`` on the observer's innovation.

        Parameters
        ----------
        f, g, c, gain : numpy.ndarray
            The observer's sample model (state, known input of the inertial
            wrench at the sample's two ends, reading) and its Kalman gain.
        innovation_covariance : numpy.ndarray, shape (6, 6)
            Covariance of the observer's innovation (its steady state).
        phi : numpy.ndarray, shape (6, 3)
            :func:`inertia_regressor` at the sample's end.
        innovation : numpy.ndarray, shape (6,)
            Reading minus the observer's prediction of it, the prediction made
            on the believed inertia.
        jump : bool
            The motion changed at the sample's start: ``phi`` held over the
            sample instead of interpolated from the last one's.
        """
        # The true inertial wrench is the believed one minus phi theta, interpolated over the
        # sample like the inertial wrench itself.
        u = f @ self.sensitivity - (g[:, :6] @ (phi if jump else self._phi_prev) + g[:, 6:] @ phi)
        s = c @ u
        pst = self.covariance @ s.T
        gain_theta = np.linalg.solve(s @ pst + innovation_covariance, pst.T).T
        self.theta += gain_theta @ (innovation - s @ self.theta)
        covariance = self.covariance - gain_theta @ pst.T
        self.covariance[:] = 0.5 * (covariance + covariance.T)
        self.sensitivity[:] = u - gain @ s
        self._phi_prev[:] = phi

    def get_state(self) -> tuple[np.ndarray, ...]:
        """Snapshot (copies)."""
        return self.theta.copy(), self.covariance.copy(), self.sensitivity.copy(), self._phi_prev.copy()

    def set_state(self, state: tuple[np.ndarray, ...]) -> None:
        """Restore a snapshot of :meth:`get_state`."""
        self.theta[:], self.covariance[:], self.sensitivity[:], self._phi_prev[:] = state
