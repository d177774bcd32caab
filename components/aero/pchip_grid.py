"""Tensor-product PCHIP on a regular three-axis grid, by per-cell linear stencils.

The interpolant is that of :mod:`components.aero.pchip` applied along the
third axis, then the second, then the first (the order of
``scipy.interpolate.RegularGridInterpolator(method="pchip")``). Its first
stage is linear in the samples once the node slopes along the third axis are
known, and so is everything the second stage needs before its slope rule:
the values at the cell's two nodes, the secants of the cell and its
neighbours, and the denominators of the harmonic-mean slopes. For every cell
these are stored once as the columns of a 4 x n matrix of their values and
third-axis slopes at the cell's two third-axis nodes, so that a query
evaluates all of them for all first-axis rows and all components with one
product by the Hermite basis of its third-axis fraction. The second stage's
slope rule and the whole first-axis stage run on Python floats. The values
agree with the stage-by-stage evaluation to rounding (a few ulp of the
samples' magnitude) and equal the samples bit for bit at the nodes.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .pchip import node_slopes

__all__ = ["PchipGrid"]

#: A slope rule: ``rule(inner, beyond, behind)``, the slope at one node of a cell from the
#: secants of the cell, of the interval beyond that node and of the one behind the cell's
#: other node (the last two are 0 where the axis has no such interval).
SlopeRule = Callable[[float, float, float], float]


def _secant_rule(inner: float, beyond: float, behind: float) -> float:
    return inner


def _interior_rule(h_inner: float, h_beyond: float) -> tuple[SlopeRule, float, float]:
    """Weighted harmonic mean of the two secants at a node, 0 where they differ in sign.

    Also returns the weights of the inner and the beyond secant in the mean's denominator.
    """
    w_inner, w_beyond = h_inner + 2.0 * h_beyond, 2.0 * h_inner + h_beyond
    total = w_inner + w_beyond

    def rule(inner: float, beyond: float, behind: float) -> float:
        return 0.0 if inner * beyond <= 0.0 else total / (w_inner / inner + w_beyond / beyond)

    return rule, w_inner / total, w_beyond / total


def _end_rule(h_end: float, h_next: float) -> SlopeRule:
    """Three-point shape-preserving slope at an end node (:func:`components.aero.pchip.end_slope`)."""
    weight, total = 2.0 * h_end + h_next, h_end + h_next

    def rule(inner: float, beyond: float, behind: float) -> float:
        d = (weight * inner - h_end * behind) / total
        if (d > 0.0) != (inner > 0.0) or (d < 0.0) != (inner < 0.0):
            return 0.0
        if ((inner > 0.0) != (behind > 0.0) or (inner < 0.0) != (behind < 0.0)) and abs(d) > 3.0 * abs(inner):
            return 3.0 * inner
        return d

    return rule


@dataclass(frozen=True)
class _AxisCell:
    """Data-independent description of one cell of one axis."""

    lo: int  # first node of the slope stencil
    hi: int  # last node of the slope stencil (inclusive)
    width: float  # cell width
    below: float  # width of the interval below the cell (1 if none)
    above: float  # width of the interval above the cell (1 if none)
    lower: SlopeRule  # slope at the cell's lower node
    upper: SlopeRule  # slope at the cell's upper node
    # Harmonic-mean denominators over their sum, (inner, beyond) secant weights; None at end nodes
    lower_weights: tuple[float, float] | None
    upper_weights: tuple[float, float] | None


def _axis_cells(x: Sequence[float]) -> list[_AxisCell]:
    n = len(x)
    cells = []
    for j in range(n - 1):
        h = x[j + 1] - x[j]
        below = x[j] - x[j - 1] if j >= 1 else 1.0
        above = x[j + 2] - x[j + 1] if j + 2 <= n - 1 else 1.0
        lower_weights = upper_weights = None
        if n == 2:
            lower = upper = _secant_rule
        else:
            if j == 0:
                lower = _end_rule(h, above)
            else:
                lower, *lower_weights = _interior_rule(h, below)
            if j + 1 == n - 1:
                upper = _end_rule(h, below)
            else:
                upper, *upper_weights = _interior_rule(h, above)
        cells.append(_AxisCell(max(j - 1, 0), min(j + 2, n - 1), h, below, above, lower, upper,
                               None if lower_weights is None else tuple(lower_weights),
                               None if upper_weights is None else tuple(upper_weights)))
    return cells


def _hermite_basis(t: float, h: float) -> tuple[float, float, float, float]:
    """Weights of the two node values and the two node slopes at fraction ``t`` of a width ``h``."""
    t2 = t * t
    t3 = t2 * t
    return 2.0 * t3 - 3.0 * t2 + 1.0, 3.0 * t2 - 2.0 * t3, h * (t3 - 2.0 * t2 + t), h * (t3 - t2)


class PchipGrid:
    """PCHIP of vector samples on a three-axis grid (see the module docstring).

    Parameters
    ----------
    grids : tuple of three sequences of float
        Strictly increasing nodes of each axis, at least 2 each.
    values : numpy.ndarray
        Samples, shape (n0, n1, n2, nc): ``nc`` components per node.

    Notes
    -----
    A cell's stencil is built at its first query and kept (at most
    ``(n0 - 1)(n1 - 1)(n2 - 1)`` matrices of ``4 x 7 r nc`` floats,
    ``r`` <= 4 first-axis rows).
    """

    def __init__(self, grids: tuple[Sequence[float], Sequence[float], Sequence[float]],
                 values: np.ndarray) -> None:
        self._values = np.asarray(values, dtype=float)
        self._grids = tuple(list(map(float, g)) for g in grids)
        self._components = self._values.shape[3]
        self._cells = tuple(_axis_cells(g) for g in self._grids)
        # d/dx2 at every node of every (x0, x1) line: the first stage needs no more.
        slopes = np.empty_like(self._values)
        for i in range(self._values.shape[0]):
            for j in range(self._values.shape[1]):
                for c in range(self._components):
                    slopes[i, j, :, c] = node_slopes(self._grids[2], self._values[i, j, :, c].tolist())
        self._slopes = slopes
        # per cell: (stencil, x2 cell width, x1 cell, x0 cell)
        self._stencils: dict[tuple[int, int, int], tuple[np.ndarray, float, _AxisCell, _AxisCell]] = {}

    def _stencil(self, i: int, j: int, k: int) -> tuple[np.ndarray, float, _AxisCell, _AxisCell]:
        """Rows of stage 2's inputs: values at the x1 nodes j, j+1; secants below, in and above
        the cell; harmonic-mean denominators at j, j+1; each for every x0 row and component."""
        ci, cj = self._cells[0][i], self._cells[1][j]
        rows = slice(ci.lo, ci.hi + 1)
        # (4, rows, n1, nc): value at k, value at k+1, slope at k, slope at k+1 (the Hermite coordinates)
        line = np.stack([self._values[rows, :, k], self._values[rows, :, k + 1],
                         self._slopes[rows, :, k], self._slopes[rows, :, k + 1]])
        x1 = self._grids[1]
        zero = np.zeros_like(line[:, :, 0])

        def secant(a: int) -> np.ndarray:
            return (line[:, :, a + 1] - line[:, :, a]) / (x1[a + 1] - x1[a])

        inside = secant(j)
        below = secant(j - 1) if j >= 1 else zero
        above = secant(j + 1) if j + 2 < len(x1) else zero
        # where the secants share their sign, slope = inner * beyond / denominator
        lower_den = zero if cj.lower_weights is None else cj.lower_weights[0] * below + cj.lower_weights[1] * inside
        upper_den = zero if cj.upper_weights is None else cj.upper_weights[0] * above + cj.upper_weights[1] * inside
        columns = [line[:, :, j], line[:, :, j + 1], below, inside, above, lower_den, upper_den]
        stencil = np.ascontiguousarray(np.stack(columns, axis=1).reshape(4, -1))
        entry = self._stencils[(i, j, k)] = (stencil, self._cells[2][k].width, cj, ci)
        return entry

    def evaluate(self, i: int, t0: float, j: int, t1: float, k: int, t2: float) -> list[float]:
        """Interpolated components in cell ``(i, j, k)`` at fractions ``t0, t1, t2`` of its widths.

        Parameters
        ----------
        i, j, k : int
            Lower node of the cell along each axis.
        t0, t1, t2 : float
            Position in the cell along each axis, 0 at the lower node, 1 at the upper one.

        Returns
        -------
        list of float
            ``nc`` components.
        """
        entry = self._stencils.get((i, j, k))
        stencil, h, cj, ci = self._stencil(i, j, k) if entry is None else entry
        # Stage 1, along x2: every row of stage 2's inputs at once
        s2 = t2 * t2
        s3 = s2 * t2
        basis = np.array((2.0 * s3 - 3.0 * s2 + 1.0, 3.0 * s2 - 2.0 * s3, h * (s3 - 2.0 * s2 + t2), h * (s3 - s2)))
        y0, y1, below, inside, above, lower_den, upper_den = (basis @ stencil).reshape(7, -1).tolist()
        # Stage 2, along x1, for every x0 row of the stencil and every component
        b0, b1, g0, g1 = _hermite_basis(t1, cj.width)
        if cj.lower_weights is not None and cj.upper_weights is not None:
            along_x1 = [
                a0 * b0 + a1 * b1 + ((p / q if (p := lo * mid) > 0.0 else 0.0) * g0
                                     + (r / u if (r := mid * hi) > 0.0 else 0.0) * g1)
                for a0, a1, lo, mid, hi, q, u in zip(y0, y1, below, inside, above, lower_den, upper_den)
            ]
        else:
            lower, upper = cj.lower, cj.upper
            along_x1 = [a0 * b0 + a1 * b1 + (lower(mid, lo, hi) * g0 + upper(mid, hi, lo) * g1)
                        for a0, a1, lo, mid, hi in zip(y0, y1, below, inside, above)]
        # Stage 3, along x0, per component
        nc = self._components
        row = (i - ci.lo) * nc
        v0, v1 = along_x1[row:row + nc], along_x1[row + nc:row + 2 * nc]
        # absent neighbours: the cell's own nodes stand in (a secant of 0, unused by the rules)
        v_below = along_x1[row - nc:row] if i > ci.lo else v0
        v_above = along_x1[row + 2 * nc:row + 3 * nc] if i + 1 < ci.hi else v1
        h, hb, ha = ci.width, ci.below, ci.above
        b0, b1, g0, g1 = _hermite_basis(t0, h)
        lower, upper = ci.lower, ci.upper
        return [a0 * b0 + a1 * b1 + (lower(mid := (a1 - a0) / h, lo := (a0 - ab) / hb, hi := (aa - a1) / ha) * g0
                                     + upper(mid, hi, lo) * g1)
                for ab, a0, a1, aa in zip(v_below, v0, v1, v_above)]
