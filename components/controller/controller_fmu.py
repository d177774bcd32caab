"""FMI 2.0 co-simulation wrapper of the MSS force controller (:mod:`components.controller.core`).

Inputs ``w_meas[1..6]`` (balance reading: wrench of the sting on the store,
balance axes), ``q[1..6]``, ``qd[1..6]`` and ``w_des_ext[1..6]`` (a desired
wrench added to the schedule, e.g. an ejector profile from another FMU).
Outputs ``tau[1..6]`` (joint-effort demands at the start of the sample),
``tau_rate[1..6]`` (their rate within the sample when ``drive_substeps`` > 1,
for actuators that interpolate their set point), ``w_des[1..6]`` (desired
wrench, holding the believed weight before ``release_time``), ``w_err[1..6]``
(measured minus desired wrench of the sample just completed) and
``f_aero_est[1..6]`` (the free-flight law's aerodynamic load estimate).

Timing: a doStep from t to t+h reads the inputs held at t and leaves in the
outputs the demands for the sample [t, t+h], so no output depends on an input
instantaneously (``dependencies`` lists none). Scheduled before the actuators
and the plant, the controller then acts on the measurements of t within the
same macro step; the row recorded at t+h pairs the plant's wrench over the
sample with the ``w_des`` it was meant to meet. The sample time is the step
size of the first doStep; a later step of another size is refused. During
initialisation the outputs are those of a first sample on the present inputs,
with the effort lag not compensated: the actuators settle on these efforts,
and the first doStep tells the controller's lag model so.

``law`` 0 is the thesis law, 1 the virtual free-flight law. The controller's
model of the arm carries a store of ``store_mass_model`` kg (the basic finner
scaled to that mass) on an arm whose base sits ``base_z`` above the floor.
A wind-off tare ``w_tare[1..6]`` (not all zero) weighs the store: the model
then takes the weighed mass, keeps the believed rotational inertia, and the
initial load ``w_aero0`` is corrected to the weighed store
(:func:`components.controller.captive.weigh_with_tare`).
``aero_model`` > 0 gives the free-flight law a prediction of the store's
aerodynamic load, the packaged tables (``aero_model_interpolation``) with
every coefficient scaled by ``aero_model``, at tunnel Mach ``mach``
(:mod:`components.controller.aero_model`).
getFMUstate/setFMUstate save the laws' internal state.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from components.actuator.sizing import joint_sizing
from components.balance.core import BalanceCore, BalanceParameters
from components.common.fmu_state import CoreStateMixin
from components.common.tunnel import GRAVITY, MSS_BASE_POSITION
from components.controller.aero_model import AeroLoadModel
from components.controller.captive import weigh_with_tare
from components.controller.core import (
    LAW_FREE_FLIGHT,
    LAW_THESIS,
    TABLE_4_7,
    ForceController,
    FreeFlightLaw,
    FreeFlightSettings,
    ThesisForceLaw,
    WrenchProfile,
)
from components.controller.filters import PidGains
from components.controller.link_drag import LinkDragModel
from components.controller.load_observer import BalanceLoadObserver
from components.controller.mechanism import MssMechanism
from components.plant.friction import DEFAULT_FRICTION, FrictionParameters
from components.plant.model import ArmModel
from components.plant.store import basic_finner_store

_EFFORT_UNITS = ("N.m", "N.m", "N", "N.m", "N.m", "N.m")
_JOINT_UNITS = ("rad", "rad", "m", "rad", "rad", "rad")
_RATE_UNITS = ("rad/s", "rad/s", "m/s", "rad/s", "rad/s", "rad/s")
_WRENCH_UNITS = ("N", "N", "N", "N.m", "N.m", "N.m")
_WRENCH_LABELS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
_DEFAULT_BALANCE = BalanceParameters.default()
_PREVIEW_SAMPLE = 1e-3  # s; the initial efforts do not depend on it
_GRAVITY = float(np.linalg.norm(GRAVITY))  # m/s2, as in the plant


@functools.lru_cache(maxsize=None)
def _rod_geometries() -> tuple:
    """Rod geometry per joint of the default actuators (None for direct drives), built once.

    Building them solves the mechanism's linkage (some milliseconds); the
    controller is built several times (previews, then the run).
    """
    return tuple(joint_sizing(j).geometry for j in range(1, 7))


def _units(name: str, units: tuple[str, ...]) -> dict[str, str]:
    return {f"{name}[{i + 1}]": unit for i, unit in enumerate(units)}


class MssForceController(CoreStateMixin, Fmi2Slave):
    """Force controller of the MSS: thesis PID law or virtual free-flight law."""

    author = "cosim project"
    description = ("MSS force controller: thesis Chapter IV PID law on J^T force error with RNEA "
                   "feedforward, or the virtual free-flight law (computed torque of the free store)")

    model_options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}

    dependencies = {name: [] for name in ("tau", "tau_rate", "w_des", "w_err", "f_aero_est", "store_inertia_est",
                                          "released")}

    units = {
        "store_mass_model": "kg", "base_z": "m", "release_time": "s",
        "ejector_force": "N", "ejector_start": "s", "ejector_duration": "s",
        "derivative_time": "s", "aero_filter_hz": "Hz", "disturbance_filter_hz": "Hz", "hold_hz": "Hz",
        "friction_model": "1", "link_drag_model": "1", "mach": "1", "lag_compensation": "1", "aero_model": "1",
        "inertia_identification": "1", **_units("store_inertia_est", ("kg.m2",) * 3),
        **_units("store_inertia_model", ("kg.m2",) * 3),
        **_units("excitation_moment", ("N.m",) * 3), **_units("excitation_hz", ("Hz",) * 3),
        "balance_reading_period": "s", "balance_average_over": "s",
        **_units("kp", ("1",) * 6), **_units("ki", ("1/s",) * 6), **_units("kd", ("s",) * 6),
        **_units("actuator_bandwidth_hz", ("Hz",) * 6),
        **_units("balance_wn", ("rad/s",) * 6), **_units("balance_zeta", ("1",) * 6),
        **_units("w_aero0", _WRENCH_UNITS), **_units("tau_dist0", _EFFORT_UNITS), **_units("w_tare", _WRENCH_UNITS),
        **_units("w_meas", _WRENCH_UNITS), **_units("q", _JOINT_UNITS), **_units("qd", _RATE_UNITS),
        **_units("w_des_ext", _WRENCH_UNITS),
        **_units("tau", _EFFORT_UNITS), **_units("tau_rate", tuple(f"{u}/s" for u in _EFFORT_UNITS)),
        **_units("w_des", _WRENCH_UNITS), **_units("w_err", _WRENCH_UNITS),
        **_units("f_aero_est", _WRENCH_UNITS),
    }

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.law = LAW_FREE_FLIGHT
        self.store_mass_model = 5.0
        self.base_z = 0.0
        self.release_time = 0.0
        self.ejector_force = 0.0
        self.ejector_start = 0.0
        self.ejector_duration = 0.0
        self.computed_torque = True
        self.differentiate_positions = True
        self.derivative_time = 0.0
        defaults = FreeFlightSettings()
        self.aero_filter_hz = defaults.aero_filter_hz
        self.disturbance_filter_hz = defaults.disturbance_filter_hz
        self.hold_hz = defaults.hold_hz
        self.friction_model = 0.0
        self.link_drag_model = 0.0
        self.aero_model = 0.0
        self.inertia_identification = 0.0
        self.aero_model_interpolation = "pchip"
        self.mach = 0.0
        self.actuator_lag = False
        self.lag_compensation = defaults.lag_compensation
        self.balance_model = False
        self.balance_reading_period = 0.0
        self.balance_average_over = 0.0
        self.midpoint = defaults.midpoint
        self.drive_substeps = defaults.drive_substeps
        self.acceleration_extrapolation = defaults.extrapolate_acceleration
        self.register_variable(Integer("law", **fixed, description="0: thesis PID law (Chapter IV); 1: virtual free-flight law"))
        self.load_observer = 0
        self.register_variable(Integer("load_observer", **fixed,
                                       description="Free-flight law: 0 load tracker on the balance model's "
                                                   "residual; 2 or 3 Kalman observer of the load (level and rate, "
                                                   "or also curvature) and the balance's modes, bandwidth "
                                                   "aero_filter_hz"))
        self.register_variable(Integer("drive_substeps", **fixed,
                                       description="Free-flight law: actuator steps per controller sample; above 1 "
                                                   "the demand is a ramp (tau + tau_rate * s)"))
        for name, text in (
            ("store_mass_model", "Store mass the controller believes (basic finner scaled to it)"),
            ("base_z", "Height of the mechanism origin above the floor (must match the plant)"),
            ("release_time", "Time of release: before it the desired wrench holds the believed weight "
                             "(free-flight law: the joints are held)"),
            ("ejector_force", "Ejector force on the store along its body z axis (belly), added to the desired wrench"),
            ("ejector_start", "Start of the ejector pulse"),
            ("ejector_duration", "Length of the ejector pulse (0: none)"),
            ("derivative_time", "Thesis law: filter time constant of the PID derivative (0: pure derivative)"),
            ("aero_filter_hz", "Free-flight law: bandwidth of the aerodynamic-load tracker"),
            ("disturbance_filter_hz", "Free-flight law: corner of the joint disturbance observer"),
            ("hold_hz", "Free-flight law: natural frequency of the joint hold before release"),
            ("friction_model", "Free-flight law: believed joint friction as a fraction of the plant's default friction"),
            ("link_drag_model", "Free-flight law: believed drag on links 3 and 4 as a fraction of the aerodynamic "
                                "module's (0: none, left to the disturbance observer)"),
            ("aero_model", "Free-flight law: predicted aerodynamic coefficients of the store as a fraction of the "
                           "tables' (0: no prediction; the load estimate is then all the observer's)"),
            ("inertia_identification", "Free-flight law with a load observer: identify the store's principal "
                                       "moments of inertia in flight, with this prior standard deviation as a "
                                       "fraction of the believed ones (0: trust them)"),
            ("mach", "Free-flight law: tunnel Mach number at sea level, for the link drag and aerodynamic models"),
            ("lag_compensation", "Free-flight law: 0 none, 1 dead-beat inversion of the believed actuator lag"),
            ("balance_reading_period", "Free-flight law: believed conversion interval of the balance's averaging "
                                       "acquisition (the balance's reading_period)"),
            ("balance_average_over", "Free-flight law: believed averaging window of the balance (its "
                                     "average_over; 0: one conversion per step)"),
        ):
            self.register_variable(Real(name, **fixed, description=text))
        self.register_variable(String("aero_model_interpolation", **fixed,
                                      description="Free-flight law: interpolation of the predicted aerodynamic "
                                                  "tables, linear or pchip"))
        for name, text in (
            ("computed_torque", "Thesis law: add the RNEA feedforward of gravity and velocity terms"),
            ("differentiate_positions", "Thesis law: feedforward rates by differentiating q (thesis Section 4.3.2)"),
            ("actuator_lag", "Free-flight law: model the actuators' effort lag (actuator_bandwidth_hz)"),
            ("balance_model", "Free-flight law: model the balance dynamics (balance_wn, balance_zeta, "
                              "default interactions)"),
            ("midpoint", "Free-flight law: efforts for the middle of the next sample"),
            ("acceleration_extrapolation", "Free-flight law: pair each reading with the acceleration extrapolated "
                                           "to its instant (else the mean over the last sample)"),
        ):
            self.register_variable(Boolean(name, **fixed, description=text))

        self._kp = np.array(TABLE_4_7.kp)
        self._ki = np.array(TABLE_4_7.ki)
        self._kd = np.array(TABLE_4_7.kd)
        self._bandwidth = np.array([joint_sizing(j).bandwidth_hz for j in range(1, 7)])
        self._balance_wn = _DEFAULT_BALANCE.wn.copy()
        self._balance_zeta = _DEFAULT_BALANCE.zeta.copy()
        self._w_aero0 = np.zeros(6)
        self._tau_dist0 = np.zeros(6)
        self._w_tare = np.zeros(6)
        self._inertia_model = np.zeros(3)
        self._excitation_moment = np.zeros(3)
        self._excitation_hz = np.zeros(3)
        for name, buffer, text in (
            ("kp", self._kp, "Thesis law: proportional gain of joint {i} (Table 4.7)"),
            ("ki", self._ki, "Thesis law: integral gain of joint {i} (Table 4.7)"),
            ("kd", self._kd, "Thesis law: derivative gain of joint {i} (Table 4.7)"),
            ("actuator_bandwidth_hz", self._bandwidth, "Free-flight law: believed effort-loop corner of actuator {i}"),
            ("balance_wn", self._balance_wn, "Free-flight law: believed natural frequency of balance channel {i}"),
            ("balance_zeta", self._balance_zeta, "Free-flight law: believed damping ratio of balance channel {i}"),
            ("w_aero0", self._w_aero0, "Free-flight law: aerodynamic load known at the start, balance axes, "
                                       "component {i} (captive reading minus believed weight)"),
            ("tau_dist0", self._tau_dist0, "Free-flight law: joint {i} disturbance known at the start (link drag)"),
            ("w_tare", self._w_tare, "Wind-off captive balance reading at the release pose, balance axes, component "
                                     "{i} (all 0: no tare); its force gives the store mass"),
            ("store_inertia_model", self._inertia_model, "Believed principal moment of inertia {i} of the store "
                                                         "about its centre of mass, balance axes, e.g. from an "
                                                         "inertial tare (all 0: the basic finner of "
                                                         "store_mass_model)"),
            ("excitation_moment", self._excitation_moment, "Inertial tare: amplitude of a sinusoidal desired "
                                                           "moment about balance axis {i} from the release on"),
            ("excitation_hz", self._excitation_hz, "Inertial tare: frequency of the desired moment about balance "
                                                   "axis {i}"),
        ):
            self._array(name, buffer, text, fixed)

        self._w_meas = np.zeros(6)
        self._q = np.zeros(6)
        self._qd = np.zeros(6)
        self._w_ext = np.zeros(6)
        signal = dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous)
        for name, buffer, text in (
            ("w_meas", self._w_meas, "Measured balance {label}: wrench of the sting on the store, balance axes"),
            ("q", self._q, "Position of joint {i}"),
            ("qd", self._qd, "Velocity of joint {i}"),
            ("w_des_ext", self._w_ext, "External desired {label} added to the schedule, balance axes"),
        ):
            self._array(name, buffer, text, signal)

        self._tau = np.zeros(6)
        self._tau_rate = np.zeros(6)
        self._w_des = np.zeros(6)
        self._w_err = np.zeros(6)
        self._f_aero = np.zeros(6)
        self._inertia_est = np.diag(basic_finner_store(float(self.store_mass_model)).inertia_matrix()).copy()
        self._released = False
        out = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous, initial=Fmi2Initial.exact)
        for name, buffer, text in (
            ("tau", self._tau, "Effort demand of joint {i} at the start of the sample"),
            ("tau_rate", self._tau_rate, "Rate of the effort demand of joint {i} within the sample "
                                         "(0 unless drive_substeps > 1)"),
            ("w_des", self._w_des, "Desired {label} of the sting on the store for the present sample, balance axes"),
            ("w_err", self._w_err, "Measured minus desired {label} of the sample just completed, balance axes"),
            ("f_aero_est", self._f_aero, "Estimated aerodynamic {label} on the store, balance axes (free-flight law)"),
            ("store_inertia_est", self._inertia_est, "Store's principal moment of inertia {i} about its centre of "
                                                     "mass, balance axes, as the controller believes it (identified "
                                                     "in flight with inertia_identification > 0)"),
        ):
            self._array(name, buffer, text, out, settable=False)
        self.register_variable(Boolean("released", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete, initial=Fmi2Initial.exact,
                                       getter=lambda: self._released,
                                       description="The store is released (time >= release_time)"))
        self._core: ForceController | None = None
        self._dt: float | None = None
        self._initializing = False
        self._preview_stale = True
        self._preview_q = np.zeros(6)

    # ----------------------------------------------------------- variables
    def _array(self, name: str, buffer: np.ndarray, text: str, kind: dict, settable: bool = True) -> None:
        is_input = kind.get("causality") == Fmi2Causality.input
        is_output = kind.get("causality") == Fmi2Causality.output
        for i in range(len(buffer)):
            def setter(value: float, i: int = i) -> None:
                buffer[i] = value
                if is_input:
                    self._preview_stale = True

            def getter(i: int = i) -> float:
                if is_output and self._initializing:
                    try:
                        self._preview()
                    except ValueError:
                        pass  # bad parameters: exitInitializationMode refuses them, with the message
                return float(buffer[i])
            self.register_variable(Real(
                f"{name}[{i + 1}]", **kind, description=text.format(i=i + 1, label=_WRENCH_LABELS[i]),
                getter=getter, setter=setter if settable else None))

    # ------------------------------------------------------------ building
    def _preview(self) -> None:
        """Outputs during initialisation: the first sample's efforts for the present inputs.

        The actuators settle on these (lag compensation off: the efforts
        themselves); the first doStep tells the lag model so.
        """
        if not self._preview_stale:
            return
        core = self._build(_PREVIEW_SAMPLE, compensate_lag=False)
        self._preview_q[:] = self._q
        self._preview_stale = False
        try:
            core.step(0.0, self._q, self._qd, self._w_meas, self._w_ext)
        except np.linalg.LinAlgError:  # inputs not propagated yet (e.g. a singular arm at q = 0)
            self._tau[:] = self._w_des[:] = self._f_aero[:] = 0.0
            return
        self._tau[:], self._w_des[:] = core.demand, core.w_des
        self._f_aero[:] = getattr(core.law, "load_estimate", 0.0)
        self._inertia_est[:] = np.diag(core.mechanism.rotational_inertia)

    def _weighed(self) -> tuple[float, np.ndarray] | None:
        """Store mass weighed by the wind-off tare and the initial load corrected to it (None: no tare)."""
        if not np.any(self._w_tare):
            return None
        return weigh_with_tare(self._w_aero0, self._w_tare, float(self.store_mass_model), _GRAVITY)

    def _build(self, dt: float, compensate_lag: bool = True) -> ForceController:
        store = basic_finner_store(float(self.store_mass_model))
        weighed = self._weighed()
        if weighed is not None:
            # The tare weighs the store: its mass, not its rotational inertia (kept as believed).
            store = replace(store, mass=weighed[0])
        if np.any(self._inertia_model):
            if not (self._inertia_model > 0.0).all():
                raise ValueError(f"store_inertia_model needs three positive moments of inertia, got "
                                 f"{self._inertia_model.tolist()}")
            store = replace(store, inertia=tuple(np.diag(self._inertia_model).ravel()))
        base = (float(MSS_BASE_POSITION[0]), float(MSS_BASE_POSITION[1]), float(self.base_z))
        arm = ArmModel(store, base_position=base)  # each model below keeps its own workspace (Data)
        mechanism = MssMechanism(arm)
        law_kind = int(self.law)
        if law_kind == LAW_THESIS:
            gains = PidGains(tuple(self._kp), tuple(self._ki), tuple(self._kd))
            law = ThesisForceLaw(mechanism, gains, dt, bool(self.differentiate_positions), float(self.derivative_time),
                                 bool(self.computed_torque))
        elif law_kind == LAW_FREE_FLIGHT:
            settings = self._settings()
            if not compensate_lag:
                settings = replace(settings, lag_compensation=0.0)
            drag = None
            if float(self.link_drag_model) > 0.0 and float(self.mach) > 0.0:
                drag = LinkDragModel(arm, float(self.mach), float(self.link_drag_model))
            observer = None
            if int(self.load_observer):
                believed = self._believed_balance()
                prior = None
                if float(self.inertia_identification) > 0.0:
                    prior = float(self.inertia_identification) * np.diag(store.inertia_matrix())
                observer = BalanceLoadObserver(believed, dt, int(self.drive_substeps), float(self.aero_filter_hz),
                                               int(self.load_observer), prior)
            prediction = None
            if float(self.aero_model) > 0.0 and float(self.mach) > 0.0:
                prediction = AeroLoadModel(arm, float(self.mach), float(self.aero_model),
                                           str(self.aero_model_interpolation))
            law = FreeFlightLaw(mechanism, settings, dt, _rod_geometries(),
                                self._balance(), drag, observer, prediction)
        else:
            raise ValueError(f"law must be {LAW_THESIS} (thesis) or {LAW_FREE_FLIGHT} (free flight), got {law_kind}")
        profile = WrenchProfile(float(self.release_time), float(self.ejector_force),
                                float(self.ejector_start), float(self.ejector_duration),
                                excitation_moment=tuple(map(float, self._excitation_moment)),
                                excitation_hz=tuple(map(float, self._excitation_hz)))
        return ForceController(mechanism, law, profile)

    def _settings(self) -> FreeFlightSettings:
        fraction = float(self.friction_model)
        friction = None
        if fraction > 0.0:
            f = DEFAULT_FRICTION
            friction = FrictionParameters(tuple(fraction * x for x in f.kinetic), tuple(fraction * x for x in f.static),
                                          tuple(fraction * x for x in f.viscous), f.stick_velocity)
        bandwidth = tuple(float(x) for x in self._bandwidth) if self.actuator_lag else (math.inf,) * 6
        weighed = self._weighed()
        initial_load = self._w_aero0 if weighed is None else weighed[1]
        return FreeFlightSettings(
            aero_filter_hz=float(self.aero_filter_hz), disturbance_filter_hz=float(self.disturbance_filter_hz),
            hold_hz=float(self.hold_hz), friction=friction, actuator_bandwidth_hz=bandwidth,
            lag_compensation=float(self.lag_compensation), initial_load=tuple(float(x) for x in initial_load),
            initial_disturbance=tuple(float(x) for x in self._tau_dist0), midpoint=bool(self.midpoint),
            drive_substeps=int(self.drive_substeps),
            extrapolate_acceleration=bool(self.acceleration_extrapolation))

    def _believed_balance(self) -> BalanceParameters:
        return _DEFAULT_BALANCE.replace(wn=self._balance_wn.copy(), zeta=self._balance_zeta.copy(),
                                        reading_period=float(self.balance_reading_period),
                                        average_over=float(self.balance_average_over))

    def _balance(self) -> BalanceCore | None:
        if not self.balance_model:
            return None
        return BalanceCore(self._believed_balance().replace(noise_std=0.0, lsb=0.0, range=np.inf))

    # ------------------------------------------------------------ FMI calls
    def enter_initialization_mode(self) -> None:
        self._initializing = True
        self._preview_stale = True

    def exit_initialization_mode(self) -> None:
        try:
            self._preview()  # also checks the parameters; the real build needs the step size
        except ValueError as error:
            self.log(f"{self.instance_name}: {error}", Fmi2Status.error)
            raise
        finally:
            self._initializing = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._core is None:
            self._dt = step_size
            self._core = self._build(step_size)
            if isinstance(self._core.law, FreeFlightLaw):
                self._core.law.reset_actuators(self._tau, self._preview_q)  # what the actuators settled on
        elif not math.isclose(step_size, self._dt, rel_tol=1e-9):
            self.log(f"{self.instance_name}: step {step_size} s differs from the sample time {self._dt} s "
                     "of the first step", Fmi2Status.error)
            return False
        core = self._core
        try:
            core.step(current_time, self._q, self._qd, self._w_meas, self._w_ext)
        except (ValueError, np.linalg.LinAlgError) as error:
            self.log(f"{self.instance_name}: step at t={current_time} s failed: {error}", Fmi2Status.error)
            return False
        if not np.all(np.isfinite(core.demand)):
            self.log(f"{self.instance_name}: non-finite demand at t={current_time} s", Fmi2Status.error)
            return False
        self._tau[:] = core.demand
        self._tau_rate[:] = getattr(core.law, "demand_rate", 0.0)
        self._w_des[:] = core.w_des
        self._w_err[:] = core.w_err
        self._f_aero[:] = getattr(core.law, "load_estimate", 0.0)
        self._inertia_est[:] = np.diag(core.mechanism.rotational_inertia)
        self._released = core.profile.released(current_time)
        return True

    def _save_core(self):
        return None if self._core is None else (self._dt, self._core.get_state(), self._tau.copy(),
                                                self._tau_rate.copy(), self._w_des.copy(), self._w_err.copy(),
                                                self._f_aero.copy(), self._released)

    def _restore_core(self, saved) -> None:
        dt, state, tau, tau_rate, w_des, w_err, f_aero, released = saved
        self._core.set_state(state)
        self._tau[:], self._tau_rate[:], self._w_des[:], self._w_err[:], self._f_aero[:] = (
            tau, tau_rate, w_des, w_err, f_aero)
        self._released = released
