"""The controller's model of the drag on the MSS links in the tunnel flow, as joint efforts.

Links 3 (the column) and 4 (the pitch arms) stand in the flow; their drag
(thesis Eq. 4.9, :meth:`components.aero.core.AeroCore.link_drag`) is a few
hundred newtons in Case 3 and follows the arm's configuration: link 3's
exposed length and link 4's projected area, which is that of a box and has a
kink wherever one of its faces turns edge-on to the flow (store pitch or yaw
through zero). A disturbance observer alone follows such a load with the lag
of its filter; the drag is a known function of ``q`` and the tunnel's
dynamic pressure, so the free-flight law can take it as a model (like the
friction model) and leave the observer what the model misses.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from components.aero.core import AeroCore, FlowConditions
from components.common.tunnel import store_attitude_elements
from components.plant.model import ArmModel

__all__ = ["LinkDragModel"]


class LinkDragModel:
    """Joint efforts ``J3^T w3 + J4^T w4`` of the link drags believed at a configuration.

    Parameters
    ----------
    arm : ArmModel
        The arm (the store's mass properties do not matter).
    mach : float
        Tunnel Mach number at sea level (0: wind off, no drag).
    scale : float
        The believed drag as a fraction of the aerodynamic module's (e.g. 0.8
        for drag coefficients believed 20 % low).
    floor_height : float
        Tunnel height of the floor (m), where link 3 leaves the flow.
    """

    def __init__(self, arm: ArmModel, mach: float, scale: float = 1.0, floor_height: float = 0.0) -> None:
        if mach < 0.0 or scale < 0.0:
            raise ValueError(f"link drag model: mach and scale must not be negative, got {mach}, {scale}")
        self.arm = arm
        self.data = arm.model.createData()
        self.aero = AeroCore(flow=FlowConditions(mach=mach))
        self.scale = float(scale)
        self.floor_height = float(floor_height)
        self._balance = arm.frame_ids["balance"]
        self._top = arm.frame_ids["link3_top"]
        self._efforts = np.zeros(arm.model.nv)

    def efforts(self, q: np.ndarray) -> np.ndarray:
        """Joint efforts of the believed link drags at ``q`` (a new array; N m, N for joint 3).

        Parameters
        ----------
        q : numpy.ndarray
            Joint positions.

        Returns
        -------
        numpy.ndarray
            The generalised forces the drags exert on the joints.
        """
        q = np.asarray(q, dtype=float)
        model, data = self.arm.model, self.data
        pin.framesForwardKinematics(model, data, q)
        yaw, pitch, _ = store_attitude_elements(data.oMf[self._balance].rotation.ravel().tolist())
        length = max(float(data.oMf[self._top].translation[2]) - self.floor_height, 0.0)
        drag3, drag4 = self.aero.link_drag(yaw, pitch, length)
        efforts = self.arm.link_drag_efforts(q, self.scale * drag3, self.scale * drag4, data=data,
                                             floor_height=self.floor_height)
        return efforts.copy()
