"""Internal six-component strain-gauge balance: true wrench in, measured wrench out.

Signal path per step of length ``dt`` (true wrench ``w`` held over the step):

1. bridge loads ``r = C @ w`` with the interaction matrix ``C``
   (identity plus small cross-talk);
2. per-channel second-order response ``x'' + 2 zeta wn x' + wn^2 x = wn^2 r``
   (the store ringing on the balance spring), discretised exactly for the
   held input: one step of ``dt`` equals two of ``dt/2`` when ``w`` is
   constant;
3. overload: a channel is overloaded when ``|w_i|`` or ``|x_i|`` exceeds its
   range; the flag latches until :meth:`BalanceCore.reset` (a test with an
   overload is invalid);
4. electronic noise, Gaussian, std per channel, from a seeded generator;
5. the analogue-to-digital converter: clipped to +-range, rounded to the LSB;
6. data acquisition (optional, ``average_over`` > 0): the ADC converts every
   ``reading_period`` within the step, each conversion with its own noise
   (4) and its own quantisation (5), as a digitising balance amplifier does
   before its digital averaging; the output is the mean of the conversions
   of the last ``average_over`` seconds (a moving average, which the
   controller's sample then decimates). The mean of ``n`` conversions has
   ``1/sqrt(n)`` of their noise and lags a ramp by
   ``(average_over - reading_period) / 2``. Quantising each conversion, not
   the mean, is what the hardware does; with the noise at ~16 LSB the mean
   resolves well below one LSB (the noise dithers the converter);
7. calibration (optional, as real balance software does): ``Ccal @ s``, by
   default ``Ccal = inv(C)`` so that the static reading is the true wrench.

Without averaging the reading is one conversion at the end of each step.

In ``ideal`` mode the measured wrench is the true one of the step (no
dynamics, noise, quantisation, clipping or averaging); the overload check
still runs.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.linalg import expm

from .sizing import (
    ADC_BITS,
    DEFAULT_ZETA,
    NOISE_FRACTION,
    RATED_STORE,
    balance_range,
    default_interaction,
    natural_frequencies,
    store_inertia,
)

__all__ = ["BalanceParameters", "BalanceState", "BalanceCore", "second_order_zoh", "bridge_step", "conversion_maps"]


def _vector(name: str, value: Any, problems: list[str]) -> np.ndarray:
    array = np.array(np.broadcast_to(np.asarray(value, dtype=float), (6,)))
    if np.isnan(array).any():
        problems.append(f"{name} has NaN entries")
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class BalanceParameters:
    """Constant description of a balance. Scalars broadcast to all six channels.

    Parameters
    ----------
    wn : array_like, shape (6,)
        Natural frequency per channel, rad/s.
    zeta : array_like, shape (6,)
        Damping ratio per channel.
    interaction : array_like, shape (6, 6)
        Bridge interaction matrix ``C`` (raw = C @ true).
    calibration : array_like, shape (6, 6), optional
        Matrix applied to the digitised bridge signals; default ``inv(C)``.
    apply_calibration : bool
        Apply ``calibration``; without it the output is the raw bridge signal.
    noise_std : array_like, shape (6,)
        Noise standard deviation, N or N·m.
    lsb : array_like, shape (6,)
        ADC resolution, N or N·m; 0 disables quantisation.
    range : array_like, shape (6,)
        Full scale, N or N·m; ``inf`` disables clipping and overload.
    ideal : bool
        Measured = true, instantaneously (within the step).
    reading_period : float
        Conversion interval of the ADC when averaging, s; every step must be a
        whole number of them.
    average_over : float
        Averaging window, s, a whole number of ``reading_period``; 0: no
        averaging, one conversion at the end of each step.
    """

    wn: np.ndarray
    zeta: np.ndarray
    interaction: np.ndarray = field(default_factory=lambda: np.eye(6))
    calibration: np.ndarray | None = None
    apply_calibration: bool = True
    noise_std: np.ndarray = 0.0
    lsb: np.ndarray = 0.0
    range: np.ndarray = np.inf
    ideal: bool = False
    reading_period: float = 0.0
    average_over: float = 0.0

    def __post_init__(self) -> None:
        problems: list[str] = []
        for name in ("wn", "zeta", "noise_std", "lsb", "range"):
            object.__setattr__(self, name, _vector(name, getattr(self, name), problems))
        if not (self.wn > 0).all() or not np.isfinite(self.wn).all():
            problems.append(f"wn must be finite and > 0 rad/s, got {self.wn.tolist()}")
        if not (self.zeta > 0).all():
            problems.append(f"zeta must be > 0, got {self.zeta.tolist()}")
        if (self.noise_std < 0).any() or (self.lsb < 0).any():
            problems.append("noise_std and lsb must be >= 0")
        if not (self.range > 0).all():
            problems.append(f"range must be > 0, got {self.range.tolist()}")
        if self.average_over < 0.0 or self.reading_period < 0.0:
            problems.append("average_over and reading_period must be >= 0 s")
        elif self.average_over > 0.0:
            if not self.reading_period > 0.0:
                problems.append("averaging needs reading_period > 0 s")
            elif abs(self.average_over / self.reading_period - round(self.average_over / self.reading_period)) > 1e-9:
                problems.append(f"average_over {self.average_over} s is not a whole number of reading_period "
                                f"{self.reading_period} s")
        c = np.array(self.interaction, dtype=float)
        cal = np.eye(6)
        if c.shape != (6, 6):
            problems.append(f"interaction must be 6x6, got shape {c.shape}")
        elif self.calibration is None:
            try:
                cal = np.linalg.inv(c)
            except np.linalg.LinAlgError:
                problems.append("interaction is singular; give a calibration matrix")
        else:
            cal = np.array(self.calibration, dtype=float)
            if cal.shape != (6, 6):
                problems.append(f"calibration must be 6x6, got shape {cal.shape}")
        if problems:
            raise ValueError("balance parameters: " + "; ".join(problems))
        c.flags.writeable = False
        cal.flags.writeable = False
        object.__setattr__(self, "interaction", c)
        object.__setattr__(self, "calibration", cal)

    @classmethod
    def default(cls, **overrides: Any) -> "BalanceParameters":
        """The MSS balance of :mod:`components.balance.sizing`, loaded with the rated 25 kg store.

        Parameters
        ----------
        **overrides
            Fields to change, e.g. ``ideal=True`` or ``wn=2000.0``.
        """
        full_scale = balance_range()
        mass, diameter, length = RATED_STORE
        values: dict[str, Any] = dict(
            wn=natural_frequencies(mass, store_inertia(mass, diameter, length)),
            zeta=DEFAULT_ZETA,
            interaction=default_interaction(full_scale),
            noise_std=NOISE_FRACTION * full_scale,
            lsb=full_scale / 2 ** (ADC_BITS - 1),
            range=full_scale,
        )
        values.update(overrides)
        return cls(**values)

    @property
    def readings_averaged(self) -> int:
        """Conversions per output: ``average_over / reading_period``, 1 without averaging."""
        return round(self.average_over / self.reading_period) if self.average_over > 0.0 else 1

    def readings_per_step(self, dt: float) -> int:
        """Conversions in a step of ``dt`` s when averaging (1 without).

        Raises
        ------
        ValueError
            If ``dt`` is not a whole number of ``reading_period``.
        """
        if not self.average_over > 0.0:
            return 1
        count = round(dt / self.reading_period)
        if count < 1 or abs(dt / self.reading_period - count) > 1e-9:
            raise ValueError(f"balance: step {dt} s is not a whole number of reading_period {self.reading_period} s")
        return count

    def replace(self, **changes: Any) -> "BalanceParameters":
        """Copy with fields changed (a new interaction recomputes the default calibration)."""
        if "interaction" in changes and "calibration" not in changes:
            changes["calibration"] = None
        return replace(self, **changes)


def second_order_zoh(wn: np.ndarray, zeta: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of ``x'' + 2 zeta wn x' + wn^2 x = wn^2 u``.

    Parameters
    ----------
    wn, zeta : numpy.ndarray, shape (n,)
        Natural frequencies (rad/s) and damping ratios.
    dt : float
        Step, s.

    Returns
    -------
    phi : numpy.ndarray, shape (n, 2, 2)
        State transition of ``(x, x')``.
    gamma : numpy.ndarray, shape (n, 2)
        Response of ``(x, x')`` to a unit input held over the step.
    """
    n = len(wn)
    augmented = np.zeros((n, 3, 3))
    augmented[:, 0, 1] = 1.0
    augmented[:, 1, 0] = -wn**2
    augmented[:, 1, 1] = -2.0 * zeta * wn
    augmented[:, 1, 2] = wn**2
    m = expm(augmented * dt)
    return m[:, :2, :2].copy(), m[:, :2, 2].copy()


def bridge_step(params: BalanceParameters, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One step of the six bridges: ``z <- a z + b w``, ``z = (x, x')`` (12), ``w`` held (6).

    Parameters
    ----------
    params : BalanceParameters
        Natural frequencies, damping ratios and the interaction matrix.
    dt : float
        Step, s.

    Returns
    -------
    a : numpy.ndarray, shape (12, 12)
    b : numpy.ndarray, shape (12, 6)
    """
    phi, gamma = second_order_zoh(params.wn, params.zeta, dt)
    channels = np.arange(6)
    a = np.zeros((12, 12))
    a[channels, channels] = phi[:, 0, 0]
    a[channels, channels + 6] = phi[:, 0, 1]
    a[channels + 6, channels] = phi[:, 1, 0]
    a[channels + 6, channels + 6] = phi[:, 1, 1]
    b = np.zeros((12, 6))
    b[:6] = gamma[:, 0, None] * params.interaction
    b[6:] = gamma[:, 1, None] * params.interaction
    return a, b


def conversion_maps(params: BalanceParameters, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Bridge signals at the ADC conversions of one step of ``dt`` s, from its start state and its held wrench.

    Parameters
    ----------
    params : BalanceParameters
        With averaging (``average_over`` > 0).
    dt : float
        Step, s, a whole number ``r`` of ``reading_period``.

    Returns
    -------
    from_state : numpy.ndarray, shape (r, 6, 12)
        Bridge signals at the ends of the ``r`` conversion intervals per unit start state ``z``.
    from_load : numpy.ndarray, shape (r, 6, 6)
        The same per unit held wrench.
    """
    count = params.readings_per_step(dt)
    a, b = bridge_step(params, dt / count)
    from_state = np.zeros((count, 6, 12))
    from_load = np.zeros((count, 6, 6))
    state, load = np.eye(12), np.zeros((12, 6))
    for n in range(count):
        state = a @ state
        load = a @ load + b
        from_state[n], from_load[n] = state[:6], load[:6]
    return from_state, from_load


@dataclass(frozen=True, eq=False)
class BalanceState:
    """Everything :meth:`BalanceCore.step` changes, including the generator state."""

    x: np.ndarray
    xd: np.ndarray
    measured: np.ndarray
    overload_channels: np.ndarray
    rng_state: dict
    conversions: np.ndarray | None = None  # averaging window, oldest first (None without averaging)


class BalanceCore:
    """Balance model (see the module docstring for the signal path).

    Parameters
    ----------
    params : BalanceParameters
    seed : int or None
        Seed of the noise generator (numpy PCG64).

    Attributes
    ----------
    measured : numpy.ndarray, shape (6,)
        Measured wrench after the last step, N and N·m (overwritten in place).
    overload : bool
        Some channel was overloaded since the last reset (latched).
    overload_channels : numpy.ndarray of bool, shape (6,)
        Which channels were overloaded since the last reset.
    bridge : numpy.ndarray, shape (6,)
        Dynamic bridge response ``x`` before noise, N and N·m.

    Examples
    --------
    >>> core = BalanceCore(BalanceParameters(wn=2000.0, zeta=0.7))
    >>> _ = core.reset(np.zeros(6))
    >>> core.step(1e-3, np.full(6, 10.0)).round(3).tolist()
    [7.257, 7.257, 7.257, 7.257, 7.257, 7.257]
    """

    def __init__(self, params: BalanceParameters, seed: int | None = None):
        self.params = params
        self._rng = np.random.Generator(np.random.PCG64(seed))
        self._cached_dt = np.nan
        # state z = (x, x') of the six channels; one step is z <- A z + B w
        self._z = np.zeros(12)
        self._a = np.zeros((12, 12))
        self._b = np.zeros((12, 6))
        self.bridge = self._z[:6]
        self._xd = self._z[6:]
        self.measured = np.zeros(6)
        self.overload_channels = np.zeros(6, dtype=bool)
        self._next = np.zeros(12)  # scratch buffers of the hot path
        self._forced = np.zeros(12)
        self._signal = np.zeros(6)
        self._noise = np.zeros(6)
        self._magnitude = np.zeros(6)
        self._exceeded = np.zeros(6, dtype=bool)
        lsb = params.lsb
        self._quantise = "all" if (lsb > 0).all() else ("some" if (lsb > 0).any() else "none")
        self._lsb_or_one = np.where(lsb > 0, lsb, 1.0)
        self._neg_range = -params.range
        self._checks_range = bool(np.isfinite(params.range).any())
        self._averages = params.average_over > 0.0 and not params.ideal
        self._window = np.zeros((params.readings_averaged, 6))  # the last conversions, a ring
        self._window_next = 0
        self._conversion_state = np.zeros((0, 12))
        self._conversion_load = np.zeros((0, 6))
        self.reset()

    @property
    def overload(self) -> bool:
        """Latched overload flag."""
        return bool(self.overload_channels.any())

    def reseed(self, seed: int | None) -> None:
        """Restart the noise generator from ``seed``."""
        self._rng = np.random.Generator(np.random.PCG64(seed))

    def reset(self, w_true: np.ndarray | None = None) -> np.ndarray:
        """Settle on a constant true wrench (default zero) and clear the overload latch.

        The bridges start at their steady state for ``w_true``; the returned
        first reading carries noise and quantisation like any other.

        Parameters
        ----------
        w_true : array_like, shape (6,), optional
            N and N·m.

        Returns
        -------
        numpy.ndarray
            The measured wrench (the ``measured`` buffer).
        """
        w = np.zeros(6) if w_true is None else np.asarray(w_true, dtype=float)
        np.matmul(self.params.interaction, w, out=self.bridge)
        self._xd[:] = 0.0
        self.overload_channels[:] = False
        self._check_overload(w)
        if self._averages:  # a window of conversions of the settled bridges
            self._window_next = 0
            self._average(np.broadcast_to(self.bridge, self._window.shape))
        else:
            self._read(w)
        return self.measured

    def _exceeds_range(self, values: np.ndarray) -> None:
        np.abs(values, out=self._magnitude)
        np.greater(self._magnitude, self.params.range, out=self._exceeded)
        np.logical_or(self.overload_channels, self._exceeded, out=self.overload_channels)

    def _check_overload(self, w: np.ndarray) -> None:
        if not self._checks_range:
            return
        self._exceeds_range(w)
        if not self.params.ideal:
            self._exceeds_range(self.bridge)

    def _read(self, w: np.ndarray) -> None:
        p = self.params
        if p.ideal:
            self.measured[:] = w
            return
        s = self._signal
        self._rng.standard_normal(out=self._noise)
        np.multiply(self._noise, p.noise_std, out=s)
        s += self.bridge
        if self._checks_range:  # the ADC saturates at full scale
            np.minimum(s, p.range, out=s)
            np.maximum(s, self._neg_range, out=s)
        if self._quantise != "none":
            raw = s.copy() if self._quantise == "some" else None
            np.divide(s, self._lsb_or_one, out=s)
            np.round(s, out=s)
            np.multiply(s, self._lsb_or_one, out=s)
            if raw is not None:
                s[p.lsb == 0.0] = raw[p.lsb == 0.0]
        if p.apply_calibration:
            np.matmul(p.calibration, s, out=self.measured)
        else:
            self.measured[:] = s

    def step(self, dt: float, w_true: np.ndarray) -> np.ndarray:
        """Advance by ``dt`` with the true wrench held.

        Parameters
        ----------
        dt : float
            Step, s (> 0).
        w_true : array_like, shape (6,)
            True interface wrench in balance axes, N and N·m.

        Returns
        -------
        numpy.ndarray, shape (6,)
            The measured wrench at the end of the step (the ``measured``
            buffer, overwritten by the next step).
        """
        if not dt > 0.0:
            raise ValueError(f"balance: step size must be > 0, got {dt}")
        w = np.asarray(w_true, dtype=float)
        if not self.params.ideal:
            if dt != self._cached_dt:
                self._discretise(dt)
            if self._averages:  # the bridges at the conversions within the step
                conversions = self._conversion_state @ self._z + self._conversion_load @ w
            np.matmul(self._a, self._z, out=self._next)
            np.matmul(self._b, w, out=self._forced)
            np.add(self._next, self._forced, out=self._z)
        self._check_overload(w)
        if self._averages:
            self._average(conversions.reshape(-1, 6))
        else:
            self._read(w)
        return self.measured

    def _average(self, bridges: np.ndarray) -> None:
        """Convert the bridge signals ``bridges`` (one row per conversion), add them to the window, read its mean."""
        p = self.params
        s = bridges + self._rng.standard_normal(bridges.shape) * p.noise_std
        if self._checks_range:
            np.clip(s, self._neg_range, p.range, out=s)
        if self._quantise != "none":
            quantised = np.round(s / self._lsb_or_one) * self._lsb_or_one
            s = np.where(p.lsb > 0.0, quantised, s)
        window, size = self._window, len(self._window)
        if len(s) >= size:
            window[:] = s[len(s) - size:]
            self._window_next = 0
        else:
            rows = (self._window_next + np.arange(len(s))) % size
            window[rows] = s
            self._window_next = int(rows[-1] + 1) % size
        mean = window.mean(axis=0)
        if p.apply_calibration:
            np.matmul(p.calibration, mean, out=self.measured)
        else:
            self.measured[:] = mean

    def _discretise(self, dt: float) -> None:
        p = self.params
        phi, gamma = second_order_zoh(p.wn, p.zeta, dt)
        channels = np.arange(6)
        self._a[:] = 0.0
        self._a[channels, channels] = phi[:, 0, 0]
        self._a[channels, channels + 6] = phi[:, 0, 1]
        self._a[channels + 6, channels] = phi[:, 1, 0]
        self._a[channels + 6, channels + 6] = phi[:, 1, 1]
        # the bridges see C @ w
        self._b[:6] = gamma[:, 0, None] * p.interaction
        self._b[6:] = gamma[:, 1, None] * p.interaction
        if self._averages:
            from_state, from_load = conversion_maps(p, dt)
            self._conversion_state = from_state.reshape(-1, 12)
            self._conversion_load = from_load.reshape(-1, 6)
        self._cached_dt = dt

    def get_state(self) -> BalanceState:
        """Snapshot of the dynamic state and the noise generator (copies)."""
        return BalanceState(
            self.bridge.copy(), self._xd.copy(), self.measured.copy(),
            self.overload_channels.copy(), copy.deepcopy(self._rng.bit_generator.state),
            np.roll(self._window, -self._window_next, axis=0) if self._averages else None,
        )

    def set_state(self, state: BalanceState) -> None:
        """Restore a snapshot taken by :meth:`get_state` (the snapshot stays reusable)."""
        self.bridge[:] = state.x
        self._xd[:] = state.xd
        self.measured[:] = state.measured
        self.overload_channels[:] = state.overload_channels
        self._rng.bit_generator.state = copy.deepcopy(state.rng_state)
        if self._averages:
            self._window[:] = state.conversions
            self._window_next = 0
