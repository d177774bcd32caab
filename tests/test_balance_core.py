"""Balance core: dynamics against the analytic step response, interaction,
quantisation, noise statistics, overload latch, ideal mode, state snapshots."""

import math

import numpy as np
import pytest

from components.balance import BalanceCore, BalanceParameters, balance_range, natural_frequencies, store_inertia
from components.balance.sizing import RATED_STORE, THESIS_STORE

# distinct channels, one overdamped, to exercise the general discretisation
WN = np.array([900.0, 1200.0, 1500.0, 2000.0, 300.0, 250.0])
ZETA = np.array([0.02, 0.05, 0.1, 0.3, 0.7, 1.5])


def analytic_step(wn: float, zeta: float, t: np.ndarray) -> np.ndarray:
    """Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2) from rest."""
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta**2)
        return 1.0 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(wd * t))
    root = wn * math.sqrt(zeta**2 - 1.0)
    s1, s2 = -zeta * wn + root, -zeta * wn - root
    return 1.0 - (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)


def plain(**changes) -> BalanceParameters:
    """Dynamics only: no interaction, noise, ADC or range."""
    return BalanceParameters(wn=WN, zeta=ZETA).replace(**changes)


def test_step_response_is_exact_at_the_samples():
    core = BalanceCore(plain())
    core.reset(np.zeros(6))
    amplitude = np.array([100.0, -200.0, 300.0, 5.0, -10.0, 20.0])
    dt, n = 1e-4, 400
    got = np.array([core.step(dt, amplitude).copy() for _ in range(n)])
    t = dt * np.arange(1, n + 1)
    expected = np.column_stack([a * analytic_step(w, z, t) for a, w, z in zip(amplitude, WN, ZETA)])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10 * np.abs(amplitude).max())
    # the lightly damped channel overshoots as it must: 1 + exp(-pi zeta / sqrt(1 - zeta^2))
    assert got[:, 0].max() / amplitude[0] == pytest.approx(1 + math.exp(-math.pi * 0.02 / math.sqrt(1 - 0.02**2)), rel=1e-3)


def test_splitting_a_step_changes_nothing_for_a_held_input():
    w = np.array([10.0, 20.0, 30.0, 1.0, 2.0, 3.0])
    one, two = BalanceCore(plain()), BalanceCore(plain())
    for core in (one, two):
        core.reset(np.zeros(6))
    for _ in range(50):
        a = one.step(2e-4, w).copy()
        two.step(1e-4, w)
        b = two.step(1e-4, w).copy()
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    # uneven splits too
    three = BalanceCore(plain())
    three.reset(np.zeros(6))
    for dt in (3e-4, 1e-4, 2.5e-4, 3.5e-4):  # sums to 1e-3
        three.step(dt, w)
    one.reset(np.zeros(6))
    for _ in range(5):
        one.step(2e-4, w)
    np.testing.assert_allclose(three.measured, one.measured, rtol=1e-12, atol=1e-12)


def test_steady_state_is_interaction_times_true_and_calibration_undoes_it():
    rng = np.random.default_rng(3)
    c = np.eye(6) + 0.01 * rng.standard_normal((6, 6))
    w = np.array([50.0, -120.0, 245.0, 3.0, -8.0, 4.0])
    raw = BalanceCore(plain(zeta=0.7, interaction=c, apply_calibration=False))
    calibrated = BalanceCore(plain(zeta=0.7, interaction=c))
    for core in (raw, calibrated):
        core.reset(np.zeros(6))
        for _ in range(2000):  # 0.2 s >> settling time 4 / (0.7 * 250) s
            core.step(1e-4, w)
    np.testing.assert_allclose(raw.measured, c @ w, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(calibrated.measured, w, rtol=1e-9, atol=1e-9)
    # reset settles on the same steady state at once
    raw.reset(w)
    np.testing.assert_allclose(raw.measured, c @ w, rtol=1e-13, atol=1e-12)


def test_quantisation_rounds_to_the_lsb():
    lsb = np.array([0.05, 0.1, 0.2, 0.001, 0.002, 0.005])
    core = BalanceCore(plain(lsb=lsb, apply_calibration=False))
    w = np.array([12.3456, -7.891, 245.04, 0.1231, -1.0009, 0.3333])
    core.reset(w)
    np.testing.assert_array_equal(core.measured, np.round(w / lsb) * lsb)
    assert np.all(np.abs(core.measured - w) <= lsb / 2 + 1e-15)
    # a load change that stays within the same LSB is invisible
    core.reset(w + 0.2 * lsb)
    np.testing.assert_array_equal(core.measured, np.round(w / lsb) * lsb)
    # lsb 0 leaves a channel unquantised
    mixed = lsb.copy()
    mixed[2] = 0.0
    core = BalanceCore(plain(lsb=mixed, apply_calibration=False))
    core.reset(w)
    expected = np.round(w / lsb) * lsb
    expected[2] = w[2]
    np.testing.assert_array_equal(core.measured, expected)


def test_adc_clips_at_the_range():
    core = BalanceCore(plain(range=[10.0, 10.0, 10.0, 1.0, 1.0, 1.0], apply_calibration=False))
    core.reset(np.array([25.0, -25.0, 5.0, 2.0, -2.0, 0.5]))
    np.testing.assert_array_equal(core.measured, [10.0, -10.0, 5.0, 1.0, -1.0, 0.5])


def test_noise_statistics_and_reproducibility():
    std = np.array([0.2, 0.375, 0.375, 0.0125, 0.015, 0.0125])
    params = plain(noise_std=std)
    w = np.array([10.0, 0.0, 245.0, 0.0, 1.0, 0.0])
    n = 20000

    def record(seed):
        core = BalanceCore(params, seed=seed)
        core.reset(w)  # at steady state: the reading is w plus noise
        return np.array([core.step(1e-3, w) - w for _ in range(n)])

    noise = record(42)
    # standard errors: std / sqrt(n) for the mean, std / sqrt(2 n) for the std
    assert np.all(np.abs(noise.mean(axis=0)) < 4.0 * std / math.sqrt(n))
    np.testing.assert_allclose(noise.std(axis=0), std, rtol=4.0 / math.sqrt(2 * n))
    # channels are independent
    corr = np.corrcoef(noise.T)
    assert np.abs(corr[~np.eye(6, dtype=bool)]).max() < 4.0 / math.sqrt(n)
    np.testing.assert_array_equal(record(42), noise)
    assert not np.array_equal(record(43), noise)


def test_overload_latches_per_channel_until_reset():
    rng = [100.0, 100.0, 100.0, 10.0, 10.0, 10.0]
    core = BalanceCore(plain(range=rng))
    core.reset(np.zeros(6))
    core.step(1e-4, [0.0, 0.0, 50.0, 0.0, 0.0, 0.0])
    assert not core.overload
    core.step(1e-4, [0.0, 0.0, 0.0, 0.0, 11.0, 0.0])  # true My above range
    assert core.overload
    for _ in range(100):
        core.step(1e-4, np.zeros(6))
    assert core.overload
    np.testing.assert_array_equal(core.overload_channels, [False, False, False, False, True, False])
    core.reset(np.zeros(6))
    assert not core.overload


def test_ringing_above_the_range_is_an_overload():
    # a step to 80 % of range on a 2 % damped channel overshoots to ~ 1.94 * 80 %
    core = BalanceCore(plain(range=100.0))
    core.reset(np.zeros(6))
    w = np.array([80.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(100):
        core.step(1e-4, w)
    assert core.overload_channels[0]
    assert not core.overload_channels[1:].any()
    # the same step to 50 % stays below the range (peak ~ 97 %)
    core.reset(np.zeros(6))
    for _ in range(100):
        core.step(1e-4, w * 0.5)
    assert not core.overload


def test_ideal_mode_is_the_true_wrench_and_draws_no_noise():
    core = BalanceCore(BalanceParameters.default(ideal=True), seed=5)
    before = core.get_state().rng_state
    w = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(core.step(1e-3, w), w)
    assert core.get_state().rng_state == before
    core.step(1e-3, [500.0, 0, 0, 0, 0, 0])  # above Fx range 400 N
    assert core.overload


def test_state_snapshot_replays_bit_for_bit():
    core = BalanceCore(BalanceParameters.default(), seed=11)
    core.reset([0.0, 0.0, 245.0, 0.0, 0.0, 0.0])
    inputs = [np.array([5.0 * k, 0.0, 245.0 - k, 0.1, 0.0, -0.1]) for k in range(20)]
    for w in inputs[:5]:
        core.step(1e-3, w)
    snapshot = core.get_state()
    first = np.array([core.step(1e-3, w).copy() for w in inputs[5:]])
    core.set_state(snapshot)
    second = np.array([core.step(1e-3, w).copy() for w in inputs[5:]])
    core.set_state(snapshot)  # a snapshot can be restored twice
    third = np.array([core.step(1e-3, w).copy() for w in inputs[5:]])
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, third)


def test_default_balance_values():
    # Table 3.2 store loads + weight share, times 1.5, rounded up to 50 N / 5 N.m
    weight = 245.0
    peaks = 1.5 * np.array([
        80 + weight * math.sin(math.radians(40)), 225 + weight, 225 + weight,
        15.0, 15 + 0.02 * weight, 10 + 0.02 * weight,
    ])
    steps = np.array([50, 50, 50, 5, 5, 5])
    np.testing.assert_array_equal(balance_range(), np.ceil(peaks / steps) * steps)
    p = BalanceParameters.default()
    np.testing.assert_allclose(p.noise_std, 5e-4 * p.range)
    np.testing.assert_allclose(p.lsb, p.range / 32768)
    # frequencies: translational sqrt(k/m) with k = FS / 20 um, m = 25 kg
    np.testing.assert_allclose(p.wn[1], math.sqrt(750.0 / 20e-6 / (245 / 9.81)))
    # pitch with the solid 1 m x 0.1 m cylinder: I = m (3 r^2 + L^2) / 12
    mass = 245 / 9.81
    np.testing.assert_allclose(p.wn[4], math.sqrt(30.0 / 0.2e-3 / (mass * (3 * 0.05**2 + 1.0) / 12)))
    assert np.all(p.wn / (2 * math.pi) > 30.0) and np.all(p.wn[:4] / (2 * math.pi) > 100.0)
    np.testing.assert_allclose(np.linalg.inv(p.interaction) @ p.interaction, np.eye(6), atol=1e-14)
    light = natural_frequencies(THESIS_STORE[0], store_inertia(*THESIS_STORE))
    heavy = natural_frequencies(RATED_STORE[0], store_inertia(*RATED_STORE))
    assert np.all(light > heavy)


def test_bad_parameters_are_reported_together():
    with pytest.raises(ValueError, match="wn must be.*zeta must be"):
        BalanceParameters(wn=[1.0, 2.0, 3.0, 4.0, 5.0, -6.0], zeta=0.0)
    with pytest.raises(ValueError, match="step size"):
        BalanceCore(plain()).step(0.0, np.zeros(6))


# --- averaging acquisition --------------------------------------------------------------

AVERAGING = dict(reading_period=1.25e-4, average_over=1e-3)  # 8 conversions per output


def test_averaging_off_is_the_single_conversion_bit_for_bit():
    rng = np.random.default_rng(4)
    loads = rng.normal(0.0, 50.0, (40, 6))
    plain = BalanceCore(BalanceParameters.default(), seed=7)
    explicit = BalanceCore(BalanceParameters.default(reading_period=0.0, average_over=0.0), seed=7)
    for core in (plain, explicit):
        core.reset(loads[0])
    for w in loads:
        assert plain.step(5e-4, w).tolist() == explicit.step(5e-4, w).tolist()


def test_averaged_noise_falls_as_the_square_root_of_the_conversions():
    params = BalanceParameters.default(interaction=np.eye(6), lsb=0.0)
    single = BalanceCore(params, seed=1)
    averaged = BalanceCore(params.replace(**AVERAGING), seed=1)
    for core in (single, averaged):
        core.reset(np.zeros(6))
    # Outputs 1 ms apart: independent means of 8 conversions each.
    samples = np.array([[core.step(5e-4, np.zeros(6)).copy() for core in (single, averaged)]
                        for _ in range(8000)])[1::2]
    ratio = samples[:, 1].std(axis=0) / samples[:, 0].std(axis=0)
    np.testing.assert_allclose(ratio, 1.0 / math.sqrt(8.0), rtol=0.06)  # 4000 samples: ~1.6 % per std


def test_averaged_ramp_is_the_mean_of_the_conversions_and_lags_by_half_the_window():
    # Noise-free; the bridges follow within 1e-30 of a conversion interval (wn = 1e6 rad/s, critical).
    params = BalanceParameters(wn=1e6, zeta=1.0, **AVERAGING)
    core = BalanceCore(params)
    rate, h = 2000.0, 1.25e-4  # N/s; the step holds the ramp at its conversions: steps of one interval
    core.reset(np.zeros(6))
    for n in range(1, 41):
        measured = core.step(h, np.full(6, rate * n * h))
    # mean of the last 8 conversions = the ramp (window - interval) / 2 = 3.5 intervals back
    np.testing.assert_allclose(measured, rate * (40 - 3.5) * h, rtol=1e-13)


def test_averaged_reading_is_the_mean_of_single_conversions_of_a_finer_step():
    # The same balance, its default dynamics and no noise: conversions within each 0.5 ms step
    # equal the readings of a single-conversion balance stepped every 0.125 ms on the held wrench.
    params = BalanceParameters.default(noise_std=0.0, lsb=0.0)
    averaged, fine = BalanceCore(params.replace(**AVERAGING)), BalanceCore(params)
    rng = np.random.default_rng(8)
    w0 = rng.normal(0.0, 100.0, 6)
    averaged.reset(w0)
    fine.reset(w0)
    readings = [fine.measured.copy()] * 8
    for w in rng.normal(0.0, 100.0, (12, 6)):
        averaged.step(5e-4, w)
        readings += [fine.step(1.25e-4, w).copy() for _ in range(4)]
        np.testing.assert_allclose(averaged.measured, np.mean(readings[-8:], axis=0), rtol=1e-12, atol=1e-10)


def test_averaging_state_snapshot_replays_and_bad_windows_are_refused():
    core = BalanceCore(BalanceParameters.default(**AVERAGING), seed=3)
    core.reset(np.full(6, 10.0))
    core.step(5e-4, np.full(6, 20.0))
    saved = core.get_state()
    first = [core.step(5e-4, np.full(6, 30.0)).copy() for _ in range(3)]
    core.set_state(saved)
    assert [core.step(5e-4, np.full(6, 30.0)).tolist() for _ in range(3)] == [f.tolist() for f in first]
    with pytest.raises(ValueError, match="whole number"):
        core.step(3e-4, np.zeros(6))
    with pytest.raises(ValueError, match="whole number of reading_period"):
        BalanceParameters.default(reading_period=3e-4, average_over=1e-3)
    with pytest.raises(ValueError, match="reading_period > 0"):
        BalanceParameters.default(average_over=1e-3)
