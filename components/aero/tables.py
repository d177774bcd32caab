"""Gridded aerodynamic coefficients over (Mach, alpha, beta), interpolated linearly or by PCHIP.

The table holds the six static coefficients of the basic finner (Missile DATCOM,
thesis Appendix C) on the grid Mach x alpha x beta. Both interpolations are exact at
the nodes and clamp a query outside the grid to the grid's edge, reporting on which
side of which axis they did so:

``"linear"``
    Trilinear, as the thesis's module. The coefficients' slopes jump at every node,
    so a store whose incidence sweeps through a node sees the rate of its load jump.
``"pchip"``
    Piecewise cubic Hermite (:mod:`components.aero.pchip`) along each axis in turn
    (evaluated by :mod:`components.aero.pchip_grid`):
    beta first, then alpha, then Mach, the order of
    ``scipy.interpolate.RegularGridInterpolator(method="pchip")``, whose values it
    reproduces. The DATCOM tables sample smooth functions of the incidence; PCHIP
    keeps the first derivative continuous across the nodes without overshooting
    them: every stage stays within the values at its interval's two nodes, so the
    result lies within the range of the eight corners of the query's cell, and it
    is monotone between monotone nodes along each axis. Its first derivative is
    continuous along Mach everywhere inside the grid, and along alpha and beta
    at the nodes of the later stages (Mach; alpha and Mach); elsewhere a kink
    remains where a secant of a later stage changes sign as the query moves,
    since the slope rule then switches to zero.
"""
from __future__ import annotations

import bisect
import csv
import math
from pathlib import Path

import numpy as np

from .pchip_grid import PchipGrid

__all__ = [
    "COEFFICIENTS",
    "INTERPOLATIONS",
    "ALPHA_PARITY",
    "BETA_PARITY",
    "DEFAULT_TABLE_PATH",
    "TableFormatError",
    "CoefficientTable",
]

#: Coefficient order of the table columns and of every coefficient vector.
COEFFICIENTS: tuple[str, ...] = ("CN", "CM", "CA", "CY", "CLN", "CLL")

#: Sign of each coefficient under alpha -> -alpha (mirror of the body in its x-y plane).
ALPHA_PARITY: dict[str, int] = {"CN": -1, "CM": -1, "CA": 1, "CY": 1, "CLN": 1, "CLL": -1}

#: Sign of each coefficient under beta -> -beta (mirror of the body in its x-z plane).
BETA_PARITY: dict[str, int] = {"CN": 1, "CM": 1, "CA": 1, "CY": -1, "CLN": -1, "CLL": -1}

#: Interpolation methods of :class:`CoefficientTable`.
INTERPOLATIONS: tuple[str, ...] = ("linear", "pchip")

#: The basic-finner table of thesis Appendix C, with its documented corrections.
DEFAULT_TABLE_PATH = Path(__file__).resolve().parent / "data" / "basic_finner_datcom.csv"


class TableFormatError(ValueError):
    """A coefficient file is not a complete, well-formed grid."""


def _cell(grid: list[float], x: float) -> tuple[int, float, int]:
    """Lower node index, fraction in the cell and clamp side (-1, 0, +1) of ``x``."""
    if x < grid[0]:
        return 0, 0.0, -1
    if x > grid[-1]:
        return len(grid) - 2, 1.0, 1
    i = min(bisect.bisect_right(grid, x) - 1, len(grid) - 2)
    return i, (x - grid[i]) / (grid[i + 1] - grid[i]), 0


class CoefficientTable:
    """Six aerodynamic coefficients on a regular Mach x alpha x beta grid.

    Parameters
    ----------
    mach : array_like
        Strictly increasing Mach nodes, shape (nm,), nm >= 2.
    alpha, beta : array_like
        Strictly increasing angle-of-attack and sideslip nodes in rad, shapes (na,), (nb,).
    values : array_like
        Coefficients, shape (nm, na, nb, 6), in the order of :data:`COEFFICIENTS`.
    interpolation : str
        One of :data:`INTERPOLATIONS` (module docstring).

    Notes
    -----
    Queries outside the grid are clamped to its edge on each axis independently;
    :meth:`interpolate` reports the clamped side per axis so that the caller decides
    which excursions matter.
    """

    def __init__(self, mach, alpha, beta, values, interpolation: str = "linear") -> None:
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {INTERPOLATIONS}, got {interpolation!r}")
        self.interpolation = interpolation
        self.mach = np.array(mach, dtype=float)
        self.alpha = np.array(alpha, dtype=float)
        self.beta = np.array(beta, dtype=float)
        self.values = np.array(values, dtype=float)
        problems = []
        for name, axis in (("mach", self.mach), ("alpha", self.alpha), ("beta", self.beta)):
            if axis.ndim != 1 or axis.size < 2 or np.any(np.diff(axis) <= 0.0):
                problems.append(f"{name} nodes must be a strictly increasing list of >= 2 values")
        expected = (self.mach.size, self.alpha.size, self.beta.size, len(COEFFICIENTS))
        if self.values.shape != expected:
            problems.append(f"values have shape {self.values.shape}, expected {expected}")
        if problems:
            raise TableFormatError("; ".join(problems))
        self._grids = (self.mach.tolist(), self.alpha.tolist(), self.beta.tolist())
        # nested lists of Python floats: the scalar interpolation avoids numpy temporaries
        self._nodes = self.values.tolist()
        self._pchip = PchipGrid(self._grids, self.values) if interpolation == "pchip" else None

    @classmethod
    def from_csv(cls, path: str | Path = DEFAULT_TABLE_PATH, interpolation: str = "linear") -> "CoefficientTable":
        """Read a long-format table: columns mach, alpha_deg, beta_deg and the coefficients.

        Lines starting with ``#`` are provenance comments. Every grid point must appear
        exactly once.

        Parameters
        ----------
        path : str or pathlib.Path
            CSV file; defaults to the basic-finner table shipped in ``data/``.
        interpolation : str
            One of :data:`INTERPOLATIONS`.

        Returns
        -------
        CoefficientTable
            The table, angles converted to rad.

        Raises
        ------
        TableFormatError
            If columns are missing, a value is not a number, or the grid is incomplete
            or has duplicates (all problems are listed).
        """
        path = Path(path)
        with path.open(newline="", encoding="utf-8") as stream:
            rows = list(csv.DictReader(line for line in stream if not line.startswith("#")))
        required = ("mach", "alpha_deg", "beta_deg") + COEFFICIENTS
        if not rows:
            raise TableFormatError(f"{path}: no data rows")
        missing = [c for c in required if c not in rows[0]]
        if missing:
            raise TableFormatError(f"{path}: missing columns {missing}")
        problems: list[str] = []
        records: dict[tuple[float, float, float], list[float]] = {}
        for line_no, row in enumerate(rows, start=1):
            try:
                key = (float(row["mach"]), float(row["alpha_deg"]), float(row["beta_deg"]))
                coefficients = [float(row[c]) for c in COEFFICIENTS]
            except (TypeError, ValueError):
                problems.append(f"data row {line_no}: not a number")
                continue
            if key in records:
                problems.append(f"data row {line_no}: duplicate grid point {key}")
            records[key] = coefficients
        machs = sorted({k[0] for k in records})
        alphas = sorted({k[1] for k in records})
        betas = sorted({k[2] for k in records})
        values = np.full((len(machs), len(alphas), len(betas), len(COEFFICIENTS)), np.nan)
        for i, m in enumerate(machs):
            for j, a in enumerate(alphas):
                for k, b in enumerate(betas):
                    if (m, a, b) in records:
                        values[i, j, k] = records[(m, a, b)]
                    else:
                        problems.append(f"grid point mach={m}, alpha={a} deg, beta={b} deg missing")
        if problems:
            raise TableFormatError(f"{path}: " + "; ".join(problems))
        return cls(machs, np.deg2rad(alphas), np.deg2rad(betas), values, interpolation)

    def mirrored_in_alpha(self) -> "CoefficientTable":
        """Extend the alpha range to negative angles with the body's mirror symmetry.

        For every node ``alpha > 0`` whose opposite is not a node, a node ``-alpha`` is
        added with the coefficients multiplied by :data:`ALPHA_PARITY`. Printed nodes
        are kept as they are.

        Returns
        -------
        CoefficientTable
            A new table; this one is unchanged.
        """
        parity = np.array([ALPHA_PARITY[c] for c in COEFFICIENTS], dtype=float)
        existing = set(self.alpha.tolist())
        added = [j for j, a in enumerate(self.alpha) if a > 0.0 and -a not in existing]
        alpha = np.concatenate([-self.alpha[added], self.alpha])
        values = np.concatenate([self.values[:, added] * parity, self.values], axis=1)
        order = np.argsort(alpha, kind="stable")
        return CoefficientTable(self.mach, alpha[order], self.beta, values[:, order], self.interpolation)

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """``((mach_min, mach_max), (alpha_min, alpha_max), (beta_min, beta_max))``, angles in rad."""
        return tuple((g[0], g[-1]) for g in self._grids)  # type: ignore[return-value]

    def interpolate(self, mach: float, alpha: float, beta: float,
                    out: np.ndarray | None = None) -> tuple[np.ndarray, tuple[int, int, int]]:
        """The six coefficients by the table's interpolation, clamped to the grid.

        Parameters
        ----------
        mach : float
            Mach number (-).
        alpha, beta : float
            Angle of attack and sideslip in rad.
        out : numpy.ndarray, optional
            Buffer of shape (6,) for the result.

        Returns
        -------
        coefficients : numpy.ndarray
            Shape (6,), order of :data:`COEFFICIENTS` (``out`` if given).
        clamped : tuple of int
            For (mach, alpha, beta): -1 if the query was below the grid and clamped to
            its lower edge, +1 if above, 0 if inside.
        """
        if out is None:
            out = np.empty(len(COEFFICIENTS))
        coefficients, clamped = self.interpolate_floats(mach, alpha, beta)
        out[:] = coefficients
        return out, clamped

    def interpolate_floats(self, mach: float, alpha: float,
                           beta: float) -> tuple[list[float], tuple[int, int, int]]:
        """:meth:`interpolate` on Python floats (the same arithmetic, bit for bit).

        Parameters
        ----------
        mach : float
            Mach number (-).
        alpha, beta : float
            Angle of attack and sideslip in rad.

        Returns
        -------
        coefficients : list of float
            Six values, order of :data:`COEFFICIENTS`.
        clamped : tuple of int
            As for :meth:`interpolate`.
        """
        if math.isnan(mach) or math.isnan(alpha) or math.isnan(beta):
            raise ValueError(f"NaN in table query (mach={mach}, alpha={alpha}, beta={beta})")
        gm, ga, gb = self._grids
        i, tm, cm = _cell(gm, mach)
        j, ta, ca = _cell(ga, alpha)
        k, tb, cb = _cell(gb, beta)
        if self._pchip is not None:
            return self._pchip.evaluate(i, tm, j, ta, k, tb), (cm, ca, cb)
        um, ua, ub = 1.0 - tm, 1.0 - ta, 1.0 - tb
        lower, upper = self._nodes[i], self._nodes[i + 1]
        l0, l1, u0, u1 = lower[j], lower[j + 1], upper[j], upper[j + 1]
        # (1 - t) * v0 + t * v1 returns v0 or v1 bit for bit when t is 0 or 1.
        coefficients = [
            ((a000 * um + a100 * tm) * ua + (a010 * um + a110 * tm) * ta) * ub
            + ((a001 * um + a101 * tm) * ua + (a011 * um + a111 * tm) * ta) * tb
            for a000, a001, a010, a011, a100, a101, a110, a111
            in zip(l0[k], l0[k + 1], l1[k], l1[k + 1], u0[k], u0[k + 1], u1[k], u1[k + 1])
        ]
        return coefficients, (cm, ca, cb)
