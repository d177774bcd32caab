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
from components.plant.model import ArmModel, drag_efforts

from .aero_model import mirrored_table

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
        # the drag needs no coefficient table: the shared one spares reading it
        self.aero = AeroCore(mirrored_table(), flow=FlowConditions(mach=mach), mirror_alpha=False)
        self.scale = float(scale)
        self.floor_height = float(floor_height)
        self._balance = arm.frame_ids["balance"]
        self._top = arm.frame_ids["link3_top"]
        self._link4 = arm.frame_ids["link4_drag"]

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
        model, data = self.arm.model, self.data
        # One pass over the joints: the joint Jacobians' pass also places the joints.
        pin.computeJointJacobians(model, data, np.asarray(q, dtype=float))
        rotation = pin.updateFramePlacement(model, data, self._balance).rotation
        top_z = pin.updateFramePlacement(model, data, self._top).translation[2]
        yaw, pitch, _ = store_attitude_elements(rotation.ravel().tolist())
        length = max(float(top_z) - self.floor_height, 0.0)
        drag3, drag4 = self.aero.link_drag(yaw, pitch, length)
        scale = self.scale
        return drag_efforts(pin.getFrameJacobian(model, data, self._top, pin.LOCAL_WORLD_ALIGNED),
                            pin.getFrameJacobian(model, data, self._link4, pin.LOCAL_WORLD_ALIGNED),
                            top_z, scale * drag3, scale * drag4, self.floor_height)
