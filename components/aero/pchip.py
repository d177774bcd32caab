"""Node slopes and cubic Hermite evaluation of the PCHIP interpolant (Fritsch-Carlson, Fritsch-Butland).

The piecewise cubic Hermite interpolating polynomial with the slope rule of
``scipy.interpolate.PchipInterpolator``: at an interior node the weighted
harmonic mean of the two adjacent secants, zero where they differ in sign or
one vanishes; at an end node the shape-preserving three-point formula. The
interpolant passes through every node, has a continuous first derivative,
and is monotone on every interval between two nodes, so it never leaves the
range of the interval's two node values. Scalar Python-float arithmetic:
the coefficient tables evaluate a few dozen of these per query.
"""
from __future__ import annotations

from typing import Sequence

__all__ = ["interior_slope", "end_slope", "node_slopes", "bracket_slopes", "hermite"]


def interior_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    """Slope at a node between an interval of width ``h0``, secant ``m0`` and one of ``h1``, ``m1``."""
    if m0 * m1 <= 0.0:
        return 0.0
    w0, w1 = 2.0 * h1 + h0, h1 + 2.0 * h0
    return (w0 + w1) / (w0 / m0 + w1 / m1)


def end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    """Slope at an end node; ``h0``, ``m0`` belong to the end interval, ``h1``, ``m1`` to its neighbour."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if (d > 0.0) != (m0 > 0.0) or (d < 0.0) != (m0 < 0.0):
        return 0.0
    if ((m0 > 0.0) != (m1 > 0.0) or (m0 < 0.0) != (m1 < 0.0)) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return d


def bracket_slopes(x: Sequence[float], y: Sequence[float], k: int) -> tuple[float, float]:
    """PCHIP slopes at nodes ``k`` and ``k + 1`` of the samples ``y`` at nodes ``x``.

    Parameters
    ----------
    x : sequence of float
        Strictly increasing nodes, at least 2. A window of a longer grid gives
        the slopes of the full grid if it holds the nodes ``k - 1`` to ``k + 2``
        (as far as they exist) and starts or ends where the grid does.
    y : sequence of float
        Samples at ``x``.
    k : int
        Index of the interval's lower node in ``x``.

    Returns
    -------
    tuple of float
        Slopes dy/dx at ``x[k]`` and ``x[k + 1]``.
    """
    n = len(x)
    if n == 2:
        secant = (y[1] - y[0]) / (x[1] - x[0])
        return secant, secant
    slopes = []
    for i in (k, k + 1):
        if i == 0:
            h0, h1 = x[1] - x[0], x[2] - x[1]
            slopes.append(end_slope(h0, h1, (y[1] - y[0]) / h0, (y[2] - y[1]) / h1))
        elif i == n - 1:
            h0, h1 = x[i] - x[i - 1], x[i - 1] - x[i - 2]
            slopes.append(end_slope(h0, h1, (y[i] - y[i - 1]) / h0, (y[i - 1] - y[i - 2]) / h1))
        else:
            h0, h1 = x[i] - x[i - 1], x[i + 1] - x[i]
            slopes.append(interior_slope(h0, h1, (y[i] - y[i - 1]) / h0, (y[i + 1] - y[i]) / h1))
    return slopes[0], slopes[1]


def node_slopes(x: Sequence[float], y: Sequence[float]) -> list[float]:
    """PCHIP slopes dy/dx at every node (as ``PchipInterpolator(x, y).derivative()(x)``).

    Parameters
    ----------
    x : sequence of float
        Strictly increasing nodes, at least 2.
    y : sequence of float
        Samples at ``x``.

    Returns
    -------
    list of float
        One slope per node.
    """
    slopes = [bracket_slopes(x, y, k)[0] for k in range(len(x) - 1)]
    slopes.append(bracket_slopes(x, y, len(x) - 2)[1])
    return slopes


def hermite(t: float, h: float, y0: float, y1: float, d0: float, d1: float) -> float:
    """Cubic Hermite value at fraction ``t`` of an interval of width ``h``.

    Parameters
    ----------
    t : float
        Position in the interval, 0 at its lower node, 1 at its upper one.
    h : float
        Interval width.
    y0, y1 : float
        Values at the nodes.
    d0, d1 : float
        Slopes at the nodes (per unit of ``x``, not of ``t``).

    Returns
    -------
    float
        The value; ``y0`` or ``y1`` bit for bit at ``t`` = 0 or 1.
    """
    t2 = t * t
    t3 = t2 * t
    return (y0 * (2.0 * t3 - 3.0 * t2 + 1.0) + y1 * (3.0 * t2 - 2.0 * t3)
            + h * (d0 * (t3 - 2.0 * t2 + t) + d1 * (t3 - t2)))
