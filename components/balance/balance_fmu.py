"""FMI 2.0 co-simulation wrapper of the MSS internal balance.

Inputs ``w_true[1..6]`` (true interface wrench in balance axes: Fx, Fy, Fz in
N, Mx, My, Mz in N·m); outputs ``w_meas[1..6]`` and the latched Boolean
``overload``. The physics is :class:`components.balance.core.BalanceCore`.

Timing: a doStep from t to t+h holds the inputs set before it and leaves the
measurement at t+h in the outputs, so no output depends on an input
instantaneously (``dependencies`` lists none). This holds in ``ideal`` mode
too: there ``w_meas`` after the step equals the ``w_true`` held over it, a
delay of one step. At the end of initialisation the balance settles on the
inputs set by then (no start-up transient).

``overload`` is a Boolean: fmpy reads and records Booleans directly.

Averaging (``average_over`` > 0): ``w_meas`` after a step is the mean of the
conversions every ``reading_period`` over the last ``average_over`` seconds
(:mod:`components.balance.core`, step 6); a controller that samples every
``average_over`` reads independent means.

getFMUstate/setFMUstate save the filter state, the overload latch, the
averaging window and the noise generator state, so a rolled-back step
replays bit for bit (``canSerializeFMUstate`` is false: the snapshot is a
Python object).
"""

from __future__ import annotations

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real

from components.balance.core import BalanceCore, BalanceParameters
from components.common.exchange import FastExchangeMixin
from components.common.fmu_state import CoreStateMixin
from components.balance.sizing import CHANNELS

_LOAD_UNITS = ("N", "N", "N", "N.m", "N.m", "N.m")


def _per_channel(name: str, unit: str | None) -> dict[str, str]:
    units = _LOAD_UNITS if unit is None else (unit,) * 6
    return {f"{name}[{i + 1}]": units[i] for i in range(6)}


class MssBalance(FastExchangeMixin, CoreStateMixin, Fmi2Slave):
    """Six-component internal strain-gauge balance of the MSS."""

    dependencies = {"w_meas": [], "overload": []}
    units = {
        **_per_channel("w_true", None),
        **_per_channel("w_meas", None),
        **_per_channel("noise_std", None),
        **_per_channel("lsb", None),
        **_per_channel("range", None),
        **_per_channel("wn", "rad/s"),
        **_per_channel("zeta", "1"),
        "interaction_scale": "1",
        "reading_period": "s",
        "average_over": "s",
    }
    model_options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": False}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "Internal six-component balance: dynamics, interaction, noise, ADC, overload"
        defaults = BalanceParameters.default()
        self.ideal = False
        self.calibrated = True
        self.seed = 0
        self.interaction_scale = 1.0
        self.reading_period = 0.0
        self.average_over = 0.0
        self._wn = defaults.wn.copy()
        self._zeta = defaults.zeta.copy()
        self._noise_std = defaults.noise_std.copy()
        self._lsb = defaults.lsb.copy()
        self._range = defaults.range.copy()
        self._w_true = np.zeros(6)
        # placeholder until initialisation ends: reads the (zero) inputs exactly
        self._core = BalanceCore(defaults.replace(ideal=True))

        parameter = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Boolean(
            "ideal", **parameter, description="measured = true wrench held over the step (no dynamics, noise, ADC)"))
        self.register_variable(Boolean(
            "calibrated", **parameter, description="apply the inverse interaction matrix to the bridge signals"))
        self.register_variable(Integer("seed", **parameter, description="seed of the noise generator"))
        self.register_variable(Real(
            "interaction_scale", **parameter,
            description="scale of the off-diagonal bridge interactions (0: none, 1: default balance)"))
        self.register_variable(Real(
            "reading_period", **parameter,
            description="ADC conversion interval when averaging; every step a whole number of them"))
        self.register_variable(Real(
            "average_over", **parameter,
            description="averaging window of the acquisition, a whole number of reading_period "
                        "(0: one conversion at the end of each step)"))
        self._register_channels("wn", self._wn, parameter, "natural frequency")
        self._register_channels("zeta", self._zeta, parameter, "damping ratio")
        self._register_channels("noise_std", self._noise_std, parameter, "noise standard deviation")
        self._register_channels("lsb", self._lsb, parameter, "ADC resolution (0: none)")
        self._register_channels("range", self._range, parameter, "full-scale range (overload and ADC clip)")
        self._register_channels(
            "w_true", self._w_true,
            dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous),
            "true interface wrench, balance axes")
        self.register_real_array(
            "w_meas", "_core.measured",
            [f"measured wrench, balance axes, {CHANNELS[i]} [{_LOAD_UNITS[i]}]" for i in range(6)],
            causality=Fmi2Causality.output, variability=Fmi2Variability.continuous, initial=Fmi2Initial.exact)
        self.register_variable(Boolean(
            "overload", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete,
            initial=Fmi2Initial.exact, getter=lambda: self._core.overload,
            description="some channel exceeded its range since the start (latched): the test is invalid"))

    def _register_channels(self, name: str, values: np.ndarray, kind: dict, description: str) -> None:
        self.register_real_array(
            name, lambda slave, b=values: b,
            [f"{description}, {CHANNELS[i]} [{self.units.get(f'{name}[{i + 1}]', '')}]" for i in range(6)], **kind)

    def _parameters(self) -> BalanceParameters:
        defaults = BalanceParameters.default()
        interaction = np.eye(6) + self.interaction_scale * (defaults.interaction - np.eye(6))
        return defaults.replace(
            wn=self._wn.copy(), zeta=self._zeta.copy(), noise_std=self._noise_std.copy(),
            lsb=self._lsb.copy(), range=self._range.copy(), interaction=interaction,
            apply_calibration=bool(self.calibrated), ideal=bool(self.ideal),
            reading_period=float(self.reading_period), average_over=float(self.average_over),
        )

    def exit_initialization_mode(self):
        self._core = BalanceCore(self._parameters(), seed=int(self.seed))
        self._core.reset(self._w_true)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._core.step(step_size, self._w_true)
        return True

