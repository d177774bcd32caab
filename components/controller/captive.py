"""What a captive hold at the release pose tells the free-flight law before the run.

In a wind-tunnel test the store is held captive in the flow before release;
the balance then reads the weight and the aerodynamic load, and the joint
efforts that hold the arm reveal the drag on the links. Before the tunnel
starts, a wind-off tare reads the weight alone, which weighs the store. A co-simulation that
starts at the release instant has no captive phase, so these readings are
given to the controller as parameters (``w_aero0``, ``tau_dist0``).
:func:`captive_estimates` computes them from the plant and aerodynamic models
the way the hold would measure them: the balance reading is that of the true
store, and the controller subtracts the weight of the store it *believes*, so
a store-mass error enters the initial load estimate as it would in a test.

Run ``python -m components.controller.captive`` to print the values of the
thesis cases (Table 5.1) for the scenario files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from components.aero.core import AeroCore, FlowConditions
from components.aero.tables import CoefficientTable
from components.common.tunnel import MSS_BASE_POSITION
from components.plant.kinematics import inverse_kinematics
from components.plant.model import ArmModel
from components.plant.store import basic_finner_store

__all__ = ["CaptiveEstimates", "captive_estimates", "weigh_with_tare"]


@dataclass(frozen=True)
class CaptiveEstimates:
    """Captive-hold readings at the release pose.

    Parameters
    ----------
    balance_reading : tuple of float
        Balance wrench with the true store held at rest (N, N m), balance axes.
    aero_load : tuple of float
        ``w_aero0``: the reading minus the believed weight, i.e. the
        controller's initial aerodynamic-load estimate (N, N m), balance axes.
    joint_disturbance : tuple of float
        ``tau_dist0``: joint efforts of the link drag (N m; N for joint 3).
    tare : tuple of float
        ``w_tare``: the balance reading with the tunnel off (the store's
        weight alone), balance axes; its force weighs the true store.
    """

    balance_reading: tuple[float, ...]
    aero_load: tuple[float, ...]
    joint_disturbance: tuple[float, ...]
    tare: tuple[float, ...] = ()


def captive_estimates(pose: Sequence[float], mach: float, store_mass: float, believed_mass: float,
                      base_z: float = 0.0, interpolation: str = "linear") -> CaptiveEstimates:
    """Captive balance reading, initial load estimate and link-drag efforts at a pose.

    Parameters
    ----------
    pose
        Store pose ``(x, y, z, yaw, pitch, roll)`` in tunnel axes (m, rad).
    mach
        Tunnel Mach number (0: wind off).
    store_mass
        True store mass (kg).
    believed_mass
        Store mass the controller believes (kg).
    base_z
        Height of the mechanism origin above the floor (m).
    interpolation
        Interpolation of the aerodynamic tables, as the aero module's
        (:data:`components.aero.tables.INTERPOLATIONS`).

    Returns
    -------
    CaptiveEstimates
    """
    base = (float(MSS_BASE_POSITION[0]), float(MSS_BASE_POSITION[1]), float(base_z))
    arm = ArmModel(basic_finner_store(store_mass), base_position=base)
    believed = ArmModel(basic_finner_store(believed_mass), base_position=base)
    q = inverse_kinematics(arm, pose)
    placement = arm.frame_placement(q, "balance")
    gravity = pin.Motion(placement.rotation.T @ arm.model.gravity.linear, np.zeros(3))
    aero_wrench = np.zeros(6)
    drag3 = drag4 = np.zeros(3)
    if mach > 0.0:
        aero = AeroCore(CoefficientTable.from_csv(interpolation=interpolation), flow=FlowConditions(mach=mach))
        aero_wrench = aero.compute(placement.rotation, np.zeros(3)).wrench.copy()
        top = arm.frame_placement(q, "link3_top").translation[2]
        drag3, drag4 = aero.link_drag(pose[3], pose[4], max(top, 0.0))
    tare = -(arm.store_inertia() * gravity).vector
    reading = tare - aero_wrench
    load = -(believed.store_inertia() * gravity).vector - reading
    zero = np.zeros(6)
    forces = arm.external_forces(q, np.zeros(6), drag3, drag4)
    disturbance = arm.rnea(q, zero, zero) - arm.rnea(q, zero, zero, forces)
    return CaptiveEstimates(tuple(map(float, reading)), tuple(map(float, load)), tuple(map(float, disturbance)),
                            tuple(map(float, tare)))


def weigh_with_tare(aero_load: Sequence[float], tare: Sequence[float], believed_mass: float,
                    gravity: float = 9.81) -> tuple[float, np.ndarray]:
    """Store mass from a wind-off tare, and the initial load estimate corrected to it.

    The tare reads the weight alone, ``-m g`` in balance axes, which weighs
    the store (its rotational inertia stays unknown). ``aero_load`` is the
    captive reading subtracted from the weight of the *believed* store; the
    believed weight at the same pose is ``believed_mass / m`` times the tare,
    so the captive reading subtracted from the tare is
    ``aero_load + (1 - believed_mass / m) tare``.

    Parameters
    ----------
    aero_load
        ``w_aero0`` (N, N m), balance axes, as :func:`captive_estimates` gives it.
    tare
        Wind-off balance reading at the same pose (N, N m).
    believed_mass
        Store mass ``aero_load`` was computed with (kg).
    gravity
        Gravitational acceleration (m/s2).

    Returns
    -------
    tuple
        The weighed mass (kg) and the corrected initial load (new array).
    """
    tare = np.asarray(tare, dtype=float)
    mass = float(np.linalg.norm(tare[:3])) / gravity
    if not mass > 0.0:
        raise ValueError("the tare reads no weight")
    return mass, np.asarray(aero_load, dtype=float) + (1.0 - believed_mass / mass) * tare


THESIS_CASES = {
    "case2": dict(pose=(2.2, 1.75, 2.0, 0.0, math.radians(-5.0), 0.0), mach=0.1, store_mass=1.0, base_z=0.85),
    "case3": dict(pose=(2.2, 2.0, 0.75, math.radians(-20.0), math.radians(30.0), 0.0), mach=0.2, store_mass=5.0,
                  base_z=0.0),
}
"""Wind-on cases of thesis Table 5.1 as the scenarios set them up (base heights: docs/thesis-errata.md)."""


def _main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description="Captive estimates of the wind-on thesis cases")
    parser.add_argument("--interpolation", default="linear", help="aerodynamic table interpolation (linear, pchip)")
    interpolation = parser.parse_args().interpolation
    for name, case in THESIS_CASES.items():
        estimates = captive_estimates(believed_mass=1.1 * case["store_mass"], interpolation=interpolation, **case)
        print(f"{name} (controller believes 1.1 x {case['store_mass']} kg, {interpolation} tables):")
        print(f"  w_aero0: [{', '.join(f'{x:.6g}' for x in estimates.aero_load)}]")
        print(f"  tau_dist0: [{', '.join(f'{x:.6g}' for x in estimates.joint_disturbance)}]")
        print(f"  w_tare: [{', '.join(f'{x:.10g}' for x in estimates.tare)}]")


if __name__ == "__main__":
    _main()
