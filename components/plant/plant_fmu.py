"""FMI 2.0 co-simulation wrapper of :class:`components.plant.core.PlantCore`.

Direct feedthrough: none. The outputs at a communication point are computed
from the state there and from the inputs held over the step just completed
(the balance wrench needs the acceleration, which depends on them); inputs
set afterwards act from the next step on. In a sampled co-simulation this is
the zero-order-hold plant, and the loop plant -> controller -> plant has no
algebraic loop.

The initial store pose (parameters ``x0`` ... ``roll0``, tunnel axes) is
solved to joint positions in ``exit_initialization_mode``; an unreachable pose
is logged (fmi2Error category) with every violated bound and the call fails.
pythonfmu 0.7 reports an exception raised there as fmi2Fatal: it offers no way
to return fmi2Error from Python. A failed step returns fmi2Discard.
``getFMUstate``/``setFMUstate`` save the joint state, the friction mode and
the held inputs, so a restored FMU repeats its steps bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from components.plant.core import PlantCore, PlantState
from components.plant.friction import DEFAULT_FRICTION, NO_FRICTION
from components.plant.model import ArmModel
from components.plant.store import basic_finner_store
from components.common.exchange import FastExchangeMixin
from components.common.fmu_state import CoreStateMixin
from components.common.tunnel import MSS_BASE_POSITION

_DEG = math.pi / 180.0
_JOINT_UNITS = ("rad", "rad", "m", "rad", "rad", "rad")
_EFFORT_UNITS = ("N.m", "N.m", "N", "N.m", "N.m", "N.m")
_RATE_UNITS = ("rad/s", "rad/s", "m/s", "rad/s", "rad/s", "rad/s")
_WRENCH_UNITS = ("N", "N", "N", "N.m", "N.m", "N.m")
_WRENCH_LABELS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
_POSE_LABELS = ("x", "y", "z", "yaw", "pitch", "roll")


def _array_units(name: str, units: tuple[str, ...]) -> dict[str, str]:
    return {f"{name}[{i + 1}]": unit for i, unit in enumerate(units)}


def plant_core(store_mass: float, friction: bool, substep: float, base_z: float) -> PlantCore:
    """The core an :class:`MssPlant` with these parameter values simulates.

    Parameters
    ----------
    store_mass
        Mass of the basic-finner store, kg.
    friction
        Joint friction (the default coefficients) on.
    substep
        Longest internal RK4 substep, s.
    base_z
        Height of the mechanism origin above the floor, m.

    Returns
    -------
    PlantCore
        At rest at joint positions zero; the caller places it.
    """
    base = (float(MSS_BASE_POSITION[0]), float(MSS_BASE_POSITION[1]), float(base_z))
    arm = ArmModel(basic_finner_store(float(store_mass)), base_position=base)
    return PlantCore(arm, friction=DEFAULT_FRICTION if friction else NO_FRICTION, substep=float(substep))


class MssPlant(FastExchangeMixin, CoreStateMixin, Fmi2Slave):
    """The MSS arm with the store on the balance (thesis Chapter III-IV plant)."""

    author = "cosim project"
    description = ("R-R-P-R-R-R model support system with the store rigidly on the balance: "
                   "Pinocchio forward dynamics, joint friction, aerodynamic and link-drag loads")

    model_options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}

    dependencies = {name: [] for name in (
        "q", "qd", "w_bal", "pose", "vel", "margin_joint", "margin_workspace", "in_workspace", "l_link3")}

    units = {
        "x0": "m", "y0": "m", "z0": "m", "yaw0": "rad", "pitch0": "rad", "roll0": "rad",
        "store_mass": "kg", "substep": "s", "base_z": "m",
        **_array_units("tau", _EFFORT_UNITS),
        **_array_units("f_store", _WRENCH_UNITS),
        **_array_units("f_link3", ("N", "N", "N")),
        **_array_units("f_link4", ("N", "N", "N")),
        **_array_units("q", _JOINT_UNITS),
        **_array_units("qd", _RATE_UNITS),
        **_array_units("w_bal", _WRENCH_UNITS),
        **_array_units("pose", ("m", "m", "m", "rad", "rad", "rad")),
        **_array_units("vel", ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")),
        "margin_joint": "1", "margin_workspace": "m", "l_link3": "m",
    }

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        # Parameters; defaults: thesis Case 3 (Table 5.1, X and Y from the mechanism origin).
        self.x0, self.y0, self.z0 = float(MSS_BASE_POSITION[0]), 2.0, 0.75
        self.yaw0, self.pitch0, self.roll0 = -20.0 * _DEG, 30.0 * _DEG, 0.0
        self.store_mass = 5.0
        self.friction = True
        self.substep = 2.5e-4
        self.base_z = 0.0
        for name, text in (
            ("x0", "Initial store position x, tunnel axes"),
            ("y0", "Initial store position y, tunnel axes"),
            ("z0", "Initial store position z (height above the floor), tunnel axes"),
            ("yaw0", "Initial store yaw (0: nose upstream; positive counter-clockwise seen from above)"),
            ("pitch0", "Initial store pitch (positive nose up)"),
            ("roll0", "Initial store roll (positive starboard down)"),
            ("store_mass", "Store mass (basic finner; 5 kg in thesis Cases 1 and 3, 1 kg in Case 2)"),
            ("substep", "Longest internal RK4 substep"),
            ("base_z", "Height of the mechanism origin (DH frame 0) above the floor; thesis: 0"),
        ):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=text))
        self.register_variable(Boolean("friction", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed,
                                       description="Joint friction (static, Coulomb, viscous) on"))

        self._margins_key: tuple | None = None  # core and joint positions of the cached margins
        self._margins_values = (0.0, 0.0, False)
        self._tau = np.zeros(6)
        self._f_store = np.zeros(6)
        self._f_link3 = np.zeros(3)
        self._f_link4 = np.zeros(3)
        inputs = dict(causality=Fmi2Causality.input, start=0.0)
        self.register_real_array("tau", "_tau", [
            f"Effort of joint {i + 1} ({'force' if i == 2 else 'torque'})" for i in range(6)], **inputs)
        self.register_real_array("f_store", "_f_store", [
            f"Aerodynamic {label} on the store at the balance centre, store axes" for label in _WRENCH_LABELS],
            **inputs)
        self.register_real_array("f_link3", "_f_link3", [
            f"Drag on link 3 (column), tunnel axis {axis}" for axis in "xyz"], **inputs)
        self.register_real_array("f_link4", "_f_link4", [
            f"Drag on link 4 (pitch arms), tunnel axis {axis}" for axis in "xyz"], **inputs)

        self._core = self._make_core()
        self._core.set_pose((self.x0, self.y0, self.z0, self.yaw0, self.pitch0, self.roll0))
        # The core updates its arrays in place; the sources find a rebuilt core's arrays.
        outputs = dict(causality=Fmi2Causality.output, initial=Fmi2Initial.exact)
        self.register_real_array("q", "_core.q", [f"Position of joint {i + 1}" for i in range(6)], **outputs)
        self.register_real_array("qd", "_core.v", [f"Velocity of joint {i + 1}" for i in range(6)], **outputs)
        self.register_real_array("w_bal", "_core.balance_wrench", [
            f"True balance {label}: wrench of the sting on the store, balance axes" for label in _WRENCH_LABELS],
            **outputs)
        self.register_real_array("pose", "_core.pose", [f"Store {label}, tunnel axes" for label in _POSE_LABELS],
                                 **outputs)
        self.register_real_array("vel", "_core.velocity", [
            f"Store {'linear' if i < 3 else 'angular'} velocity about tunnel axis {'xyz'[i % 3]}" for i in range(6)],
            **outputs)
        self.register_variable(Real("margin_joint", causality=Fmi2Causality.output, initial=Fmi2Initial.exact,
                                    getter=lambda: self._margins()[0],
                                    description="Smallest normalised joint-limit margin (1 mid-travel, 0 on a limit)"))
        self.register_variable(Real("margin_workspace", causality=Fmi2Causality.output, initial=Fmi2Initial.exact,
                                    getter=lambda: self._margins()[1],
                                    description="Distance of the store point to the nearest workspace face (< 0 outside)"))
        self.register_variable(Boolean("in_workspace", causality=Fmi2Causality.output, initial=Fmi2Initial.exact,
                                       getter=lambda: self._margins()[2],
                                       description="Store in the workspace and every joint within its travel"))
        self.register_variable(Real("l_link3", causality=Fmi2Causality.output, initial=Fmi2Initial.exact,
                                    getter=lambda: self._core.link3_length,
                                    description="Length of link 3 (column) inside the test section"))

    # ----------------------------------------------------------- variables
    def _margins(self) -> tuple[float, float, bool]:
        """Joint and workspace margins and the in-workspace flag, computed once per state."""
        core = self._core
        key = (core, core.q.tolist())
        if key != self._margins_key:
            joint, workspace = core.joint_margin, core.workspace_margin
            self._margins_values = (joint, workspace, workspace >= 0.0 and joint >= 0.0)
            self._margins_key = key
        return self._margins_values

    def _make_core(self) -> PlantCore:
        return plant_core(self.store_mass, self.friction, self.substep, self.base_z)

    # ------------------------------------------------------------ FMI calls
    def _setup_core(self) -> None:
        core = self._make_core()
        core.set_inputs(self._tau, self._f_store, self._f_link3, self._f_link4)
        core.set_pose((self.x0, self.y0, self.z0, self.yaw0, self.pitch0, self.roll0))
        self._core = core

    def enter_initialization_mode(self) -> None:
        # Outputs read during initialization (to propagate connected values)
        # must already reflect the parameters set before this call; a pose
        # that cannot be solved is reported when initialization ends.
        try:
            self._setup_core()
        except ValueError:
            pass

    def exit_initialization_mode(self) -> None:
        try:
            self._setup_core()  # parameters may also have been set during initialization
        except ValueError as error:  # UnreachablePoseError and bad parameters
            self.log(f"{self.instance_name}: {error}", Fmi2Status.error)
            raise

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            self._core.step(step_size, self._tau, self._f_store, self._f_link3, self._f_link4)
        except (ValueError, np.linalg.LinAlgError) as error:
            self.log(f"{self.instance_name}: step at t={current_time} s failed: {error}", Fmi2Status.error)
            return False
        if not all(map(math.isfinite, self._core.q.tolist())):
            self.log(f"{self.instance_name}: non-finite joint state at t={current_time + step_size} s",
                     Fmi2Status.error)
            return False
        return True

    def _save_core(self) -> dict:
        return self._core.get_state().as_dict()

    def _restore_core(self, saved: dict) -> None:
        self._core.set_state(PlantState.from_dict(saved))
