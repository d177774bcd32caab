"""The controller's prediction of the store's aerodynamic load: a copy of the aerodynamic tables.

A captive-trajectory test starts from a pre-test prediction of the store's
aerodynamics (Missile DATCOM). Evaluated at the store pose and velocity the
controller computes from ``q`` and ``qd`` through its believed kinematics,
that prediction follows the load's fast changes (the store's incidence
sweeping through the tables) without the lag of an estimator; the load
observer is then left the residual, the measured load minus the prediction,
which is small and changes slowly. The prediction is not the truth: its own
interpolation of the tables and a scale on the coefficients stand for the
prediction's error (e.g. linear interpolation against a PCHIP plant, or
coefficients 10 % low).
"""
from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

from components.aero.core import AeroCore, FlowConditions
from components.aero.tables import DEFAULT_TABLE_PATH, CoefficientTable
from components.plant.model import ArmModel

__all__ = ["AeroLoadModel", "mirrored_table"]


@functools.lru_cache(maxsize=None)
def mirrored_table(interpolation: str = "linear") -> CoefficientTable:
    """The shipped coefficient table extended to negative alpha, read once per process and interpolation.

    The controller is built several times (previews during initialisation, then
    for the sample time); reading and mirroring the table each time costs some
    9 ms, about 30 controller samples. The table is never modified, so every
    model can share it (its cache of PCHIP stencils is filled on demand).

    Parameters
    ----------
    interpolation : str
        ``"linear"`` or ``"pchip"``.

    Returns
    -------
    CoefficientTable
        What :class:`~components.aero.core.AeroCore` makes of the shipped table.
    """
    return CoefficientTable.from_csv(DEFAULT_TABLE_PATH, interpolation).mirrored_in_alpha()


class AeroLoadModel:
    """Predicted aerodynamic wrench on the store, balance axes at the balance centre.

    Parameters
    ----------
    arm : ArmModel
        The believed arm (kinematics only: the store's mass does not matter).
    mach : float
        Tunnel Mach number at sea level (0: wind off, no load).
    scale : float
        The predicted coefficients as a fraction of the tables' (e.g. 0.9).
    interpolation : str
        Interpolation of the predicted tables, ``"linear"`` or ``"pchip"``.

    Notes
    -----
    The store's body axes are the balance axes and the moments are taken
    about the centre of gravity, which is the balance centre of the nominal
    store (:mod:`components.common.tunnel`): the tables' wrench is the load
    in the controller's task coordinates.
    """

    def __init__(self, arm: ArmModel, mach: float, scale: float = 1.0, interpolation: str = "pchip") -> None:
        if mach < 0.0 or scale < 0.0:
            raise ValueError(f"aerodynamic load model: mach and scale must not be negative, got {mach}, {scale}")
        self.arm = arm
        self.data = arm.model.createData()
        self.aero = AeroCore(mirrored_table(interpolation), flow=FlowConditions(mach=mach), mirror_alpha=False)
        self.scale = float(scale)
        self._frame = arm.frame_ids["balance"]
        self._load = np.zeros(6)
        self._model = arm.model
        self._store_wrench = self.aero.store_wrench

    def load(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Predicted load on the store at joint positions ``q`` and rates ``qd`` (a new array).

        Parameters
        ----------
        q, qd : numpy.ndarray
            Joint positions (rad, m) and rates (rad/s, m/s).

        Returns
        -------
        numpy.ndarray
            (Fx, Fy, Fz, Mx, My, Mz) in balance axes, N and N m.
        """
        model, data, frame = self._model, self.data, self._frame
        pin.forwardKinematics(model, data, q, qd)
        rotation = pin.updateFramePlacement(model, data, frame).rotation
        vx, vy, vz = pin.getFrameVelocity(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear.tolist()
        load = self._load
        load[:] = self._store_wrench(rotation.ravel().tolist(), vx, vy, vz)
        return self.scale * load
