"""Interpolation, incidence angles, store wrench and link drag of the aerodynamic module."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from components.aero.attitude import (
    R_TUNNEL_FROM_FLOW_FACING,
    pose_angles_from_rotation,
    quaternion_from_rotation,
    rotation_from_pose_angles,
    rotation_from_quaternion,
)
from components.aero.core import AeroCore, FlowConditions, shift_moment_reference
from components.aero.tables import ALPHA_PARITY, BETA_PARITY, COEFFICIENTS, DEFAULT_TABLE_PATH, CoefficientTable

DEG = math.pi / 180.0
SREF, LREF = 0.007854, 0.1


def raw_rows() -> list[dict[str, float]]:
    with DEFAULT_TABLE_PATH.open(encoding="utf-8") as stream:
        return [{k: float(v) for k, v in row.items()}
                for row in csv.DictReader(line for line in stream if not line.startswith("#"))]


@pytest.fixture(scope="module")
def table() -> CoefficientTable:
    return CoefficientTable.from_csv()


def node(mach: float, alpha_deg: float, beta_deg: float) -> np.ndarray:
    for row in raw_rows():
        if (row["mach"], row["alpha_deg"], row["beta_deg"]) == (mach, alpha_deg, beta_deg):
            return np.array([row[c] for c in COEFFICIENTS])
    raise KeyError((mach, alpha_deg, beta_deg))


# --- interpolation -------------------------------------------------------------------

def test_interpolation_is_exact_at_every_node(table):
    for row in raw_rows():
        values, clamped = table.interpolate(row["mach"], row["alpha_deg"] * DEG, row["beta_deg"] * DEG)
        assert clamped == (0, 0, 0)
        assert values.tolist() == [row[c] for c in COEFFICIENTS]


def test_interpolation_matches_scipy_between_nodes(table):
    reference = RegularGridInterpolator((table.mach, table.alpha, table.beta), table.values, method="linear")
    rng = np.random.default_rng(7)
    points = np.column_stack([rng.uniform(0.1, 0.3, 200), rng.uniform(-5, 40, 200) * DEG,
                              rng.uniform(-40, 40, 200) * DEG])
    expected = reference(points)
    for point, value in zip(points, expected):
        np.testing.assert_allclose(table.interpolate(*point)[0], value, rtol=0, atol=1e-12)


def test_interpolation_is_linear_along_each_axis(table):
    mid_alpha = table.interpolate(0.2, 12.5 * DEG, 20 * DEG)[0]
    np.testing.assert_allclose(mid_alpha, 0.5 * (node(0.2, 10, 20) + node(0.2, 15, 20)), atol=1e-13)
    quarter_mach = table.interpolate(0.125, 30 * DEG, -10 * DEG)[0]
    np.testing.assert_allclose(quarter_mach, 0.75 * node(0.1, 30, -10) + 0.25 * node(0.2, 30, -10), atol=1e-13)


def test_out_of_range_queries_clamp_and_report_the_side(table):
    values, clamped = table.interpolate(0.35, 50 * DEG, -60 * DEG)
    assert clamped == (1, 1, -1)
    assert values.tolist() == node(0.3, 40, -40).tolist()
    values, clamped = table.interpolate(0.02, -10 * DEG, 0.0)
    assert clamped == (-1, -1, 0)
    assert values.tolist() == node(0.1, -5, 0).tolist()


def test_alpha_mirror_extends_the_table_by_parity(table):
    mirrored = table.mirrored_in_alpha()
    assert np.allclose(np.rad2deg(mirrored.alpha), np.arange(-40, 45, 5))
    parity = np.array([ALPHA_PARITY[c] for c in COEFFICIENTS])
    np.testing.assert_array_equal(mirrored.interpolate(0.2, -20 * DEG, 30 * DEG)[0], parity * node(0.2, 20, 30))
    # The printed alpha = -5 row is kept (it has fewer digits than the +5 row).
    np.testing.assert_array_equal(mirrored.interpolate(0.1, -5 * DEG, -40 * DEG)[0], node(0.1, -5, -40))


def test_incomplete_table_is_refused(tmp_path):
    lines = DEFAULT_TABLE_PATH.read_text(encoding="utf-8").splitlines()
    broken = tmp_path / "broken.csv"
    broken.write_text("\n".join(lines[:-1]) + "\n", encoding="utf-8")
    with pytest.raises(ValueError, match="beta=40.0 deg missing"):
        CoefficientTable.from_csv(broken)


# --- attitude convention --------------------------------------------------------------

def test_pose_angles_round_trip_through_matrix_and_quaternion():
    for yaw, pitch, roll in [(0.3, -0.4, 1.2), (-2.0, 0.7, -2.9), (0.0, 0.0, 0.0)]:
        rotation = rotation_from_pose_angles(yaw, pitch, roll)
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-15)
        np.testing.assert_allclose(pose_angles_from_rotation(rotation), (yaw, pitch, roll), atol=1e-14)
        np.testing.assert_allclose(rotation_from_quaternion(quaternion_from_rotation(rotation)), rotation, atol=1e-15)
    np.testing.assert_array_equal(rotation_from_pose_angles(0, 0, 0), R_TUNNEL_FROM_FLOW_FACING)


def test_nose_direction_matches_the_thesis_sting_kinematics():
    # Eq. 3.19 (d6 term): sting axis (sin t5 cos t124, sin t5 sin t124, cos t5), with the
    # Appendix B m-file's t124 = pi + yaw and t5 = pi/2 - pitch.
    for yaw, pitch in [(-20 * DEG, 30 * DEG), (35 * DEG, -5 * DEG)]:
        t124, t5 = math.pi + yaw, math.pi / 2 - pitch
        sting = [math.sin(t5) * math.cos(t124), math.sin(t5) * math.sin(t124), math.cos(t5)]
        np.testing.assert_allclose(rotation_from_pose_angles(yaw, pitch, 0.7)[:, 0], sting, atol=1e-15)


# --- incidence -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def aero() -> AeroCore:
    return AeroCore(flow=FlowConditions(mach=0.2))


def angles(aero, yaw=0.0, pitch=0.0, roll=0.0, velocity=(0.0, 0.0, 0.0)):
    data = aero.compute_pose((0, 0, 0, yaw, pitch, roll), velocity)
    return data.alpha / DEG, data.beta / DEG


def test_pure_pitch_is_angle_of_attack(aero):
    np.testing.assert_allclose(angles(aero, pitch=12 * DEG), (12, 0), atol=1e-12)
    np.testing.assert_allclose(angles(aero, pitch=-3 * DEG), (-3, 0), atol=1e-12)


def test_pure_yaw_is_sideslip(aero):
    # Positive yaw turns the nose toward -y_T, the wind then comes from starboard.
    np.testing.assert_allclose(angles(aero, yaw=15 * DEG), (0, 15), atol=1e-12)


def test_roll_exchanges_the_incidence_planes(aero):
    np.testing.assert_allclose(angles(aero, pitch=20 * DEG, roll=90 * DEG), (0, 20), atol=1e-12)
    np.testing.assert_allclose(angles(aero, pitch=20 * DEG, roll=-90 * DEG), (0, -20), atol=1e-12)
    np.testing.assert_allclose(angles(aero, pitch=20 * DEG, roll=180 * DEG), (-20, 0), atol=1e-12)


def test_combined_yaw_and_pitch_use_planar_angles(aero):
    # Thesis Case 3 attitude: yaw -20 deg, pitch 30 deg. Relative velocity in body axes
    # u = cos(y)cos(p), v = sin(y), w = cos(y)sin(p) -> tan(beta) = tan(y)/cos(p).
    alpha, beta = angles(aero, yaw=-20 * DEG, pitch=30 * DEG)
    assert alpha == pytest.approx(30.0, abs=1e-12)
    assert beta == pytest.approx(math.degrees(math.atan(math.tan(-20 * DEG) / math.cos(30 * DEG))), abs=1e-12)


def test_store_velocity_changes_the_incidence(aero):
    speed = 0.2 * 340.294
    alpha, _ = angles(aero, velocity=(0.0, 0.0, -5.0))  # falling store: wind from below
    assert alpha == pytest.approx(math.degrees(math.atan(5.0 / speed)), abs=1e-12)
    data = aero.compute_pose((0, 0, 0, 0.3, 0.2, 0.1), (speed, 0.0, 0.0))  # moving with the air
    assert data.airspeed == 0.0 and not data.wrench.any()
    attitude_only = AeroCore(flow=FlowConditions(mach=0.2), use_store_velocity=False)
    assert angles(attitude_only, pitch=7 * DEG, velocity=(3.0, 4.0, -5.0)) == pytest.approx((7, 0), abs=1e-12)


# --- wrench ---------------------------------------------------------------------------

def test_wrench_is_q_s_c_at_a_node(aero):
    data = aero.compute_pose((0, 0, 0, 0, 10 * DEG, 0), (0, 0, 0))
    q = 0.5 * 1.225 * (0.2 * 340.294) ** 2
    cn, cm, ca, cy, cln, cll = node(0.2, 10, 0)
    expected = [-q * SREF * ca, q * SREF * cy, -q * SREF * cn, q * SREF * LREF * cll, q * SREF * LREF * cm,
                q * SREF * LREF * cln]
    assert data.dynamic_pressure == pytest.approx(q, rel=1e-14)
    np.testing.assert_allclose(data.wrench, expected, rtol=1e-12, atol=1e-12)
    assert data.wrench[2] < 0 and data.wrench[4] < 0  # lift up (-z body), nose-down restoring moment


def test_wrench_at_an_off_axis_node():
    # Choose the store velocity so that the relative flow hits alpha = 20, beta = 10 deg
    # exactly at the zero attitude: (u, v, w) = V (1, tan 10, tan 20) in body axes.
    speed_of_sound = 340.294
    flow_speed = 45.0  # relative Mach 0.143, between the 0.1 and 0.2 nodes
    u, v, w = flow_speed, flow_speed * math.tan(10 * DEG), flow_speed * math.tan(20 * DEG)
    airspeed = math.sqrt(u * u + v * v + w * w)
    core = AeroCore(flow=FlowConditions(mach=flow_speed / speed_of_sound, speed_of_sound=speed_of_sound))
    data = core.compute(R_TUNNEL_FROM_FLOW_FACING, np.array([flow_speed - u, v, -w]))
    assert (data.alpha / DEG, data.beta / DEG) == pytest.approx((20, 10), abs=1e-12)
    mach = airspeed / speed_of_sound
    assert 0.1 < mach < 0.2
    c = (1 - (mach - 0.1) / 0.1) * node(0.1, 20, 10) + (mach - 0.1) / 0.1 * node(0.2, 20, 10)
    q = 0.5 * 1.225 * airspeed ** 2
    expected = q * SREF * np.array([-c[2], c[3], -c[0], LREF * c[5], LREF * c[1], LREF * c[4]])
    np.testing.assert_allclose(data.wrench, expected, rtol=1e-11)
    assert all(abs(x) > 1e-3 for x in data.wrench)


def test_mirrored_attitude_mirrors_the_wrench(aero):
    a = aero.compute_pose((0, 0, 0, 13 * DEG, 17 * DEG, 0), (0, 0, 0)).wrench.copy()
    b = aero.compute_pose((0, 0, 0, -13 * DEG, 17 * DEG, 0), (0, 0, 0)).wrench.copy()
    np.testing.assert_allclose(b, a * [1, -1, 1, -1, 1, -1], rtol=1e-13)


def test_moment_reference_transfer():
    at_cg = AeroCore(flow=FlowConditions(mach=0.2)).compute_pose((0, 0, 0, 5 * DEG, 10 * DEG, 0), (0, 0, 0)).wrench
    offset = np.array([-0.25, 0.0, 0.0])  # a balance centre 0.25 m aft of the CG
    shifted = AeroCore(flow=FlowConditions(mach=0.2), moment_reference=offset).compute_pose(
        (0, 0, 0, 5 * DEG, 10 * DEG, 0), (0, 0, 0)).wrench
    fx, fy, fz = at_cg[:3]
    # M_B = M_A + (r_A - r_B) x F with r_A - r_B = (0.25, 0, 0).
    expected_moment = at_cg[3:] + np.array([0.0, -0.25 * fz, 0.25 * fy])
    np.testing.assert_allclose(shifted[:3], at_cg[:3], rtol=1e-15)
    np.testing.assert_allclose(shifted[3:], expected_moment, rtol=1e-13)
    np.testing.assert_allclose(shift_moment_reference(at_cg, offset), shifted, rtol=1e-13)


def test_out_of_table_flag(aero):
    assert not aero.compute_pose((0, 0, 0, 40 * DEG, 0, 0), (0, 0, 0)).out_of_table  # on the edge node
    assert aero.compute_pose((0, 0, 0, 45 * DEG, 0, 0), (0, 0, 0)).out_of_table
    assert aero.compute_pose((0, 0, 0, 0, 41 * DEG, 0), (0, 0, 0)).out_of_table
    assert not aero.compute_pose((0, 0, 0, 0, -30 * DEG, 0), (0, 0, 0)).out_of_table  # mirrored range
    slow = AeroCore(flow=FlowConditions(mach=0.05))
    data = slow.compute_pose((0, 0, 0, 0, 10 * DEG, 0), (0, 0, 0))
    assert data.clamped[0] == -1 and not data.out_of_table  # incompressible limit, held at M = 0.1
    assert AeroCore(flow=FlowConditions(mach=0.3)).compute_pose((0, 0, 0, 0, 0, 0), (0, 0, 0)).out_of_table is False
    assert AeroCore(flow=FlowConditions(mach=0.32)).compute_pose((0, 0, 0, 0, 0, 0), (0, 0, 0)).out_of_table


# --- links ----------------------------------------------------------------------------

def test_table_4_3_dynamic_pressure_is_mach_0_1_at_sea_level():
    assert FlowConditions(mach=0.1).dynamic_pressure == pytest.approx(709.28, abs=0.005)


def test_link_drag_follows_eq_4_9():
    core = AeroCore(flow=FlowConditions(mach=0.1))
    q = FlowConditions(mach=0.1).dynamic_pressure
    f3, f4 = core.link_drag(0.0, 0.0, 0.75)
    np.testing.assert_allclose(f3, [q * 1.2 * 0.2 * 0.75, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(f4, [q * 1.2 * 0.08, 0, 0], rtol=1e-15)
    assert core.link4_projected_area(90 * DEG, 0.0) == pytest.approx(0.12)  # side-on
    assert core.link4_projected_area(0.0, 90 * DEG) == pytest.approx(0.12)  # top-on
    yaw, pitch = -20 * DEG, 30 * DEG
    expected = 0.08 * math.cos(yaw) * math.cos(pitch) + 0.12 * math.sin(-yaw) + 0.12 * math.cos(yaw) * math.sin(pitch)
    assert core.link4_projected_area(yaw, pitch) == pytest.approx(expected, rel=1e-15)
    assert not core.link_drag(0.0, 0.0, -0.3)[0].any()


# --- PCHIP interpolation ----------------------------------------------------------------

@pytest.fixture(scope="module")
def smooth() -> CoefficientTable:
    return CoefficientTable.from_csv(interpolation="pchip").mirrored_in_alpha()


def sequential_pchip(table: CoefficientTable, mach: float, alpha: float, beta: float) -> np.ndarray:
    """scipy's PchipInterpolator along beta, then alpha, then Mach (RegularGridInterpolator's order)."""
    from scipy.interpolate import PchipInterpolator

    along_beta = PchipInterpolator(table.beta, table.values, axis=2)(beta)
    along_alpha = PchipInterpolator(table.alpha, along_beta, axis=1)(alpha)
    return PchipInterpolator(table.mach, along_alpha, axis=0)(mach)


def test_pchip_is_exact_at_every_node():
    table = CoefficientTable.from_csv(interpolation="pchip")
    for row in raw_rows():
        values, clamped = table.interpolate(row["mach"], row["alpha_deg"] * DEG, row["beta_deg"] * DEG)
        assert clamped == (0, 0, 0)
        assert values.tolist() == [row[c] for c in COEFFICIENTS]


def test_pchip_matches_scipy_between_nodes(smooth):
    rng = np.random.default_rng(11)
    points = np.column_stack([rng.uniform(0.1, 0.3, 100), rng.uniform(-40, 40, 100) * DEG,
                              rng.uniform(-40, 40, 100) * DEG])
    for point in points:
        np.testing.assert_allclose(smooth.interpolate(*point)[0], sequential_pchip(smooth, *point), rtol=0, atol=1e-12)


@pytest.mark.parametrize("shape", [(3, 10, 9), (2, 2, 2), (4, 3, 5), (5, 7, 2)])
def test_pchip_matches_scipy_on_uneven_grids_of_any_size(shape):
    # Uneven nodes give every slope rule (end, interior, two-node secant) unequal weights.
    rng = np.random.default_rng(sum(shape))
    grids = [np.sort(rng.uniform(0.0, 1.0, n)) + np.arange(n) for n in shape]
    values = rng.standard_normal(shape + (6,))
    values[..., 0] = np.cumsum(np.abs(values[..., 0]), axis=1)  # a monotone coefficient too
    table = CoefficientTable(*grids, values, "pchip")
    for _ in range(300):
        point = [rng.uniform(g[0], g[-1]) for g in grids]
        np.testing.assert_allclose(table.interpolate(*point)[0], sequential_pchip(table, *point), rtol=0,
                                   atol=1e-13 * np.abs(values).max())
    # Outside the grid the query clamps to its edge on each axis.
    edge = [g[-1] for g in grids]
    values_out, clamped = table.interpolate(*(np.array(edge) + 0.5))
    assert clamped == (1, 1, 1)
    assert values_out.tolist() == values[-1, -1, -1].tolist()


def one_sided_slopes(table: CoefficientTable, axis: int, at: tuple[float, float, float], h: float) -> tuple:
    """Slopes of the coefficients just below and just above ``at`` along ``axis``."""
    step = np.zeros(3)
    step[axis] = h
    point = np.array(at)
    centre = table.interpolate(*point)[0]
    below = (centre - table.interpolate(*(point - step))[0]) / h
    above = (table.interpolate(*(point + step))[0] - centre) / h
    return below, above


# Along Mach everywhere, along alpha at Mach nodes, along beta at alpha and Mach nodes: elsewhere
# a kink remains where a later stage's secant changes sign (tables.py).
@pytest.mark.parametrize("axis, node", [(1, (0.2, 20 * DEG, -15 * DEG)), (2, (0.2, 15 * DEG, -10 * DEG)),
                                        (0, (0.2, 17 * DEG, 25 * DEG)), (1, (0.15, -10 * DEG, 7 * DEG))])
def test_pchip_slopes_are_continuous_across_a_node_where_linear_ones_jump(smooth, table, axis, node):
    h = 1e-6 if axis == 0 else 1e-6 * DEG
    below, above = one_sided_slopes(smooth, axis, node, h)
    scale = np.abs(below).max()
    assert np.abs(above - below).max() < 1e-4 * scale
    below, above = one_sided_slopes(table.mirrored_in_alpha(), axis, node, h)
    assert np.abs(above - below).max() > 1e-2 * scale


def test_pchip_keeps_the_mirror_symmetries(smooth):
    alpha_parity = np.array([ALPHA_PARITY[c] for c in COEFFICIENTS])
    beta_parity = np.array([BETA_PARITY[c] for c in COEFFICIENTS])
    # The printed beta columns are mirror images to their print resolution only.
    beta_asymmetry = np.abs(smooth.values[:, :, ::-1] - beta_parity * smooth.values).max(axis=(0, 1, 2))
    rng = np.random.default_rng(3)
    for mach, alpha, beta in zip(rng.uniform(0.1, 0.3, 30), rng.uniform(15, 40, 30) * DEG,
                                 rng.uniform(-40, 40, 30) * DEG):
        c = smooth.interpolate(mach, alpha, beta)[0]
        # Exact in alpha where the slopes do not reach the printed -5 deg row (which is kept as printed).
        np.testing.assert_allclose(smooth.interpolate(mach, -alpha, beta)[0], alpha_parity * c, rtol=1e-12,
                                   atol=1e-12)
        assert np.all(np.abs(smooth.interpolate(mach, alpha, -beta)[0] - beta_parity * c) <= beta_asymmetry + 1e-12)


def test_pchip_stays_within_its_cell_and_is_monotone_between_monotone_nodes(smooth):
    rng = np.random.default_rng(5)
    grid = (smooth.mach, smooth.alpha, smooth.beta)
    for point in np.column_stack([rng.uniform(0.1, 0.3, 60), rng.uniform(-40, 40, 60) * DEG,
                                  rng.uniform(-40, 40, 60) * DEG]):
        cell = [np.searchsorted(g, x) for g, x in zip(grid, point)]
        corners = smooth.values[cell[0] - 1:cell[0] + 1, cell[1] - 1:cell[1] + 1, cell[2] - 1:cell[2] + 1]
        c = smooth.interpolate(*point)[0]
        assert np.all(c >= corners.min(axis=(0, 1, 2)) - 1e-12) and np.all(c <= corners.max(axis=(0, 1, 2)) + 1e-12)
    # Along alpha at a (Mach, beta) node, wherever three successive nodes rise (or fall), so does PCHIP.
    j_cn = COEFFICIENTS.index("CN")
    line = smooth.values[1, :, 6, j_cn]  # Mach 0.2, beta 20 deg
    alphas = np.linspace(smooth.alpha[0], smooth.alpha[-1], 1601)
    curve = np.array([smooth.interpolate(0.2, a, 20 * DEG)[0][j_cn] for a in alphas])
    for j in range(len(line) - 1):
        inside = (alphas >= smooth.alpha[j]) & (alphas <= smooth.alpha[j + 1])
        steps = np.diff(curve[inside])
        if line[j + 1] > line[j]:
            assert np.all(steps >= -1e-12)
        elif line[j + 1] < line[j]:
            assert np.all(steps <= 1e-12)


def test_unknown_interpolation_is_refused():
    with pytest.raises(ValueError, match="interpolation"):
        CoefficientTable.from_csv(interpolation="cubic")


def test_aero_core_with_pchip_tables_is_exact_at_a_node_and_smooth_between():
    linear = AeroCore(flow=FlowConditions(mach=0.2), use_store_velocity=False)
    smooth_core = AeroCore(CoefficientTable.from_csv(interpolation="pchip"), flow=FlowConditions(mach=0.2),
                           use_store_velocity=False)
    at_node = (0, 0, 0, 0.0, 20 * DEG, 0)
    np.testing.assert_allclose(smooth_core.compute_pose(at_node, (0, 0, 0)).wrench,
                               linear.compute_pose(at_node, (0, 0, 0)).wrench, rtol=1e-13)
    between = (0, 0, 0, 0.0, 22 * DEG, 0)
    difference = smooth_core.compute_pose(between, (0, 0, 0)).wrench - linear.compute_pose(between, (0, 0, 0)).wrench
    assert 1e-4 < np.abs(difference).max() < 0.1 * np.abs(linear.compute_pose(between, (0, 0, 0)).wrench).max()
