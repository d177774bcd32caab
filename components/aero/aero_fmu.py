"""FMI 2.0 co-simulation slave of the aerodynamic module (:class:`components.aero.core.AeroCore`).

Stateless: every output is an instantaneous function of the inputs, computed when an
output is read after an input changed, so that set-then-get works without a doStep.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real, String

from components.aero.core import (
    SEA_LEVEL_DENSITY,
    SEA_LEVEL_SPEED_OF_SOUND,
    AeroCore,
    FlowConditions,
)
from components.aero.tables import DEFAULT_TABLE_PATH, CoefficientTable
from components.common.exchange import FastExchangeMixin

_STORE_INPUTS = ["pose[4]", "pose[5]", "pose[6]", "vel[1]", "vel[2]", "vel[3]"]


def _mark_dirty(slave: "MssAero") -> None:
    """An input was written: the outputs are recomputed at the next read."""
    slave._dirty = True


def _names(base: str, n: int) -> list[str]:
    return [f"{base}[{i}]" for i in range(1, n + 1)]


class MssAero(FastExchangeMixin, Fmi2Slave):
    """Aerodynamic loads on the store (DATCOM tables) and on MSS links 3 and 4.

    Inputs are the store pose and velocity in tunnel axes (``pose`` = x, y, z, yaw,
    pitch, roll with the convention of :mod:`components.aero.attitude`; ``vel`` = the
    centre-of-gravity velocity and the angular velocity, the latter unused since the
    tables have no damping derivatives) and the joint positions ``q``
    (only ``q[3]``, the prismatic joint, is used: link 3 exposed length =
    ``q[3] + link3_length_offset``). ``f_store`` is the wrench in store body axes about
    the CG shifted by ``moment_reference_x`` along the body x axis.
    """

    author = "cosim project"
    description = "Basic-finner aerodynamic wrench (Missile DATCOM tables) and MSS link drag"

    #: Direct feedthrough: output -> inputs it depends on instantaneously.
    dependencies = {
        **{name: list(_STORE_INPUTS) for name in _names("f_store", 6)},
        "alpha": list(_STORE_INPUTS),
        "beta": list(_STORE_INPUTS),
        "dynamic_pressure": list(_STORE_INPUTS),
        "out_of_table": list(_STORE_INPUTS),
        "f_link3[1]": ["q[3]"], "f_link3[2]": [], "f_link3[3]": [],
        "f_link4[1]": ["pose[4]", "pose[5]"], "f_link4[2]": [], "f_link4[3]": [],
    }

    #: Stateless: the FMU state is the inputs, whose setters invalidate the outputs.
    model_options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}

    units = {
        "mach": "1", "rho": "kg/m3", "speed_of_sound": "m/s", "moment_reference_x": "m",
        "link3_length_offset": "m",
        **{n: u for n, u in zip(_names("pose", 6), ["m"] * 3 + ["rad"] * 3)},
        **{n: u for n, u in zip(_names("vel", 6), ["m/s"] * 3 + ["rad/s"] * 3)},
        **{n: u for n, u in zip(_names("q", 6), ["rad", "rad", "m", "rad", "rad", "rad"])},
        **{n: u for n, u in zip(_names("f_store", 6), ["N"] * 3 + ["N.m"] * 3)},
        **{n: "N" for n in _names("f_link3", 3) + _names("f_link4", 3)},
        "alpha": "rad", "beta": "rad", "dynamic_pressure": "Pa",
    }

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.mach = 0.1
        self.rho = SEA_LEVEL_DENSITY
        self.speed_of_sound = SEA_LEVEL_SPEED_OF_SOUND
        self.enable_links = True
        self.use_store_velocity = True
        self.moment_reference_x = 0.0
        self.link3_length_offset = 0.0
        self.table_file = ""
        self.interpolation = "linear"
        # array signals, exchanged one array at a time (FastExchangeMixin)
        self._pose = np.zeros(6)
        self._vel = np.zeros(6)
        self._q = np.zeros(6)
        self._f_store = np.zeros(6)
        self._f_link3 = np.zeros(3)
        self._f_link4 = np.zeros(3)
        self._alpha = 0.0
        self._beta = 0.0
        self._dynamic_pressure = 0.0
        self._out_of_table = False
        self._core: AeroCore | None = None
        self._dirty = True

        par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Real("mach", description="Free-stream Mach number of the tunnel", **par))
        self.register_variable(Real("rho", description="Air density", **par))
        self.register_variable(Real("speed_of_sound", description="Speed of sound", **par))
        self.register_variable(Boolean("enable_links", description="Compute the drag on links 3 and 4", **par))
        self.register_variable(Boolean(
            "use_store_velocity",
            description="Incidence and dynamic pressure from the store velocity relative to the air "
                        "(false: from the attitude and free stream only, as in the thesis)", **par))
        self.register_variable(Real(
            "moment_reference_x",
            description="Body-x position of the moment reference point from the CG (+ toward the nose)", **par))
        self.register_variable(Real(
            "link3_length_offset", description="Exposed length of link 3 when q[3] = 0", **par))
        self.register_variable(String(
            "table_file", description="Coefficient CSV; empty: the packaged basic-finner table", **par))
        self.register_variable(String(
            "interpolation",
            description="Table interpolation: linear (as the thesis) or pchip (continuous slopes, no overshoot)",
            **par))

        for base, attr, what in (("pose", "_pose", "Store pose x, y, z, yaw, pitch, roll (tunnel axes)"),
                                 ("vel", "_vel", "Store CG velocity and angular velocity (tunnel axes)"),
                                 ("q", "_q", "MSS joint positions (q[3] prismatic, m)")):
            self.register_real_array(base, attr, [f"{what}, component {i + 1}" for i in range(6)],
                                     on_write=_mark_dirty, causality=Fmi2Causality.input,
                                     variability=Fmi2Variability.continuous)

        out = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                   initial=Fmi2Initial.exact)
        for base, attr, n, what in (("f_store", "_f_store", 6, "Store wrench Fx, Fy, Fz, Mx, My, Mz (body axes)"),
                                    ("f_link3", "_f_link3", 3, "Drag force on link 3 (tunnel axes)"),
                                    ("f_link4", "_f_link4", 3, "Drag force on link 4 (tunnel axes)")):
            self.register_real_array(base, lambda slave, a=attr: slave._read(a),
                                     [f"{what}, component {i + 1}" for i in range(n)], **out)
        for name, what in (("alpha", "Angle of attack"), ("beta", "Sideslip angle"),
                           ("dynamic_pressure", "Dynamic pressure of the flow relative to the store")):
            self.register_variable(Real(name, description=what,
                                        getter=lambda n=name: float(self._read("_" + n)), **out))
        # FMI 2.0 allows no continuous Booleans.
        self.register_variable(Boolean(
            "out_of_table", description="Incidence or Mach number outside the table (coefficients clamped)",
            getter=lambda: bool(self._read("_out_of_table")),
            causality=Fmi2Causality.output, variability=Fmi2Variability.discrete, initial=Fmi2Initial.exact))

    def _table_path(self) -> Path:
        if self.table_file:
            return Path(self.table_file)
        bundled = Path(self.resources or "") / DEFAULT_TABLE_PATH.name
        return bundled if self.resources and bundled.is_file() else DEFAULT_TABLE_PATH

    def exit_initialization_mode(self) -> None:
        flow = FlowConditions(mach=self.mach, density=self.rho, speed_of_sound=self.speed_of_sound)
        self._core = AeroCore(CoefficientTable.from_csv(self._table_path(), self.interpolation), flow=flow,
                              moment_reference=(self.moment_reference_x, 0.0, 0.0),
                              use_store_velocity=self.use_store_velocity)
        self._dirty = True

    def _read(self, attribute: str):
        """An output buffer, recomputed first if an input changed since the last read."""
        if self._dirty and self._core is not None:
            self._recompute()
        return self.__dict__[attribute]

    def _recompute(self) -> None:
        pose = self._pose.tolist()
        data = self._core.compute_pose(pose, self._vel.tolist())
        self._f_store[:] = data.wrench
        self._alpha, self._beta = data.alpha, data.beta
        self._dynamic_pressure = data.dynamic_pressure
        self._out_of_table = data.out_of_table
        if self.enable_links:
            f3, f4 = self._core.link_drag(pose[3], pose[4], float(self._q[2]) + self.link3_length_offset)
            self._f_link3[:], self._f_link4[:] = f3, f4
        else:
            self._f_link3[:] = (0.0, 0.0, 0.0)
            self._f_link4[:] = (0.0, 0.0, 0.0)
        self._dirty = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        return True
