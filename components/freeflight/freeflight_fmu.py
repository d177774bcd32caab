"""FMI 2.0 co-simulation slave of the store in free flight (:class:`FreeFlightCore`).

It has no inputs: the aerodynamic module is embedded, so its outputs never feed
through. The RK4 state is part of the FMU state (get/set FMU state) so that a master
can roll it back.
"""
from __future__ import annotations

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real, String

from components.common.exchange import FastExchangeMixin
from components.common.fmu_state import CoreStateMixin
from components.aero.core import SEA_LEVEL_DENSITY, SEA_LEVEL_SPEED_OF_SOUND, AeroCore, FlowConditions
from components.aero.tables import CoefficientTable
from components.freeflight.core import (
    STANDARD_GRAVITY,
    FreeFlightCore,
    StoreMassProperties,
    basic_finner_mass_properties,
)

_OUTPUTS = [f"pose[{i}]" for i in range(1, 7)] + [f"vel[{i}]" for i in range(1, 7)]
_DIAGNOSTICS = ["alpha", "beta", "out_of_table"]


class StoreFreeFlight(FastExchangeMixin, CoreStateMixin, Fmi2Slave):
    """The basic-finner store flying freely in the tunnel flow (reference truth).

    Pose and velocity follow :mod:`components.aero.attitude`: ``pose`` = CG position
    x, y, z (tunnel axes) and yaw, pitch, roll; ``vel`` = CG velocity and angular
    velocity in tunnel axes. With ``inertia_from_geometry`` the inertia is derived from
    ``mass`` (:func:`basic_finner_mass_properties`), otherwise ``inertia_axial`` and
    ``inertia_transverse`` are used.
    """

    author = "cosim project"
    description = "Basic-finner store in free flight under gravity and DATCOM aerodynamics"

    #: No inputs, hence no direct feedthrough.
    dependencies = {name: [] for name in _OUTPUTS + _DIAGNOSTICS}

    #: The RK4 state travels with the FMU state (see ``_get_fmu_state``).
    model_options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}

    units = {
        **{f"pose0[{i}]": u for i, u in zip(range(1, 7), ["m"] * 3 + ["rad"] * 3)},
        **{f"vel0[{i}]": u for i, u in zip(range(1, 7), ["m/s"] * 3 + ["rad/s"] * 3)},
        **{f"pose[{i}]": u for i, u in zip(range(1, 7), ["m"] * 3 + ["rad"] * 3)},
        **{f"vel[{i}]": u for i, u in zip(range(1, 7), ["m/s"] * 3 + ["rad/s"] * 3)},
        "mass": "kg", "inertia_axial": "kg.m2", "inertia_transverse": "kg.m2",
        "mach": "1", "rho": "kg/m3", "speed_of_sound": "m/s", "gravity": "m/s2", "substep": "s",
        "alpha": "rad", "beta": "rad",
    }

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        default_inertia = basic_finner_mass_properties(5.0).inertia
        self.pose0 = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
        self.vel0 = np.zeros(6)
        self.mass = 5.0
        self.inertia_from_geometry = True
        self.inertia_axial = float(default_inertia[0, 0])
        self.inertia_transverse = float(default_inertia[1, 1])
        self.mach = 0.1
        self.rho = SEA_LEVEL_DENSITY
        self.speed_of_sound = SEA_LEVEL_SPEED_OF_SOUND
        self.enable_aero = True
        self.use_store_velocity = True
        self.gravity = STANDARD_GRAVITY
        self.substep = 1e-3
        self.interpolation = "linear"
        self._core: FreeFlightCore | None = None
        # pose and velocity of the present state, read by the outputs
        self._pose_values: np.ndarray | None = None
        self._velocity_values: np.ndarray | None = None

        par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        for base, what in (("pose0", "Initial pose x, y, z, yaw, pitch, roll"),
                           ("vel0", "Initial CG velocity and angular velocity (tunnel axes)")):
            self.register_real_array(base, base, [f"{what}, component {i + 1}" for i in range(6)], **par)
        for name, what in (("mass", "Store mass"),
                           ("inertia_axial", "Roll inertia about the CG (if not from geometry)"),
                           ("inertia_transverse", "Pitch and yaw inertia about the CG (if not from geometry)"),
                           ("mach", "Free-stream Mach number of the tunnel"),
                           ("rho", "Air density"), ("speed_of_sound", "Speed of sound"),
                           ("gravity", "Gravitational acceleration along -z"),
                           ("substep", "Largest RK4 substep")):
            self.register_variable(Real(name, description=what, **par))
        for name, what in (("inertia_from_geometry", "Derive the inertia from the mass and basic-finner geometry"),
                           ("enable_aero", "Apply the aerodynamic wrench"),
                           ("use_store_velocity", "Incidence from the store velocity relative to the air")):
            self.register_variable(Boolean(name, description=what, **par))
        self.register_variable(String(
            "interpolation",
            description="Aerodynamic table interpolation, as the aero module's: linear or pchip", **par))

        out = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                   initial=Fmi2Initial.exact)
        self.register_real_array("pose", type(self)._pose, [f"Store pose, component {i + 1}" for i in range(6)],
                                 **out)
        self.register_real_array("vel", type(self)._velocity,
                                 [f"Store velocity (tunnel axes), component {i + 1}" for i in range(6)], **out)
        self.register_variable(Real("alpha", description="Angle of attack", getter=lambda: self._aero_value("alpha"), **out))
        self.register_variable(Real("beta", description="Sideslip angle", getter=lambda: self._aero_value("beta"), **out))
        self.register_variable(Boolean("out_of_table", description="Incidence or Mach number outside the table",
                                       getter=lambda: bool(self._aero_value("out_of_table")),
                                       causality=Fmi2Causality.output, variability=Fmi2Variability.discrete,
                                       initial=Fmi2Initial.exact))

    def exit_initialization_mode(self) -> None:
        if self.inertia_from_geometry:
            mass_properties = basic_finner_mass_properties(self.mass)
        else:
            mass_properties = StoreMassProperties(
                self.mass, np.diag([self.inertia_axial, self.inertia_transverse, self.inertia_transverse]))
        aero = None
        if self.enable_aero:
            flow = FlowConditions(mach=self.mach, density=self.rho, speed_of_sound=self.speed_of_sound)
            aero = AeroCore(CoefficientTable.from_csv(interpolation=self.interpolation), flow=flow,
                            use_store_velocity=self.use_store_velocity)
        self._core = FreeFlightCore(mass_properties, aero=aero, gravity=self.gravity, substep=self.substep)
        self._core.reset(self.pose0, self.vel0)
        self._refresh_diagnostics()

    def _pose(self) -> np.ndarray:
        return self.pose0 if self._core is None else self._pose_values

    def _velocity(self) -> np.ndarray:
        return self.vel0 if self._core is None else self._velocity_values

    def _refresh_diagnostics(self) -> None:
        # Outputs once per state; the aero workspace holds the last RK4 stage: re-evaluate
        # it at the step's end state.
        core = self._core
        if core is not None:
            self._pose_values = core.pose  # a copy of the present state's
            self._velocity_values = core.velocity
            core.refresh_aero()

    def _aero_value(self, name: str) -> float:
        if self._core is None or self._core.aero is None:
            return 0.0
        return getattr(self._core.aero.data, name)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._core.step(step_size)
        self._refresh_diagnostics()
        return True

    def _save_core(self) -> list | None:
        return None if self._core is None else self._core.state.tolist()

    def _restore_core(self, saved: list) -> None:
        self._core.state[:] = saved
        self._refresh_diagnostics()
