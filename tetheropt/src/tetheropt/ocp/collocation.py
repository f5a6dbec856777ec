"""Legendre pseudospectral building blocks on the reference interval tau in [-1, 1] (NumPy only).

Two node families are provided, both described by the *degree* ``N`` of the state polynomial,
so that every interval carries ``N + 1`` state support points:

* **LGL** (Legendre-Gauss-Lobatto): the ``N + 1`` points ``-1, +1`` and the roots of ``P_N'``.
  All points are collocation points. Quadrature is exact for polynomials of degree ``<= 2N - 1``.
* **LGR** (flipped-free, standard Legendre-Gauss-Radau): the ``N`` points ``-1`` and the roots of
  ``(P_{N-1} + P_N) / (1 + tau)``; the end point ``+1`` is added as a non-collocated support point.
  Quadrature on the ``N`` LGR points is exact for degree ``<= 2N - 2``.

Interior nodes come from the Golub-Welsch eigenvalue method for Jacobi polynomials
(:func:`scipy.special.roots_jacobi`), which stays accurate for N in the hundreds. The
differentiation matrix uses the barycentric formula with the "negative sum trick" for its
diagonal (Baltensperger & Trummer 2003), which is better conditioned than the closed-form
LGL matrix of Fahroo & Ross (2001) at high N; both are the same matrix in exact arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.special import eval_legendre, roots_jacobi

SCHEMES = ("lgl", "lgr")


@dataclass(frozen=True)
class Collocation:
    """Nodes and operators of one reference interval.

    Attributes
    ----------
    scheme: ``"lgl"`` or ``"lgr"``.
    degree: polynomial degree ``N`` of the state (``N + 1`` support points).
    points: the ``N + 1`` state support points in [-1, 1], increasing.
    colloc: indices into ``points`` of the collocation points (all for LGL, the first N for LGR).
    weights: quadrature weights at the collocation points (sum to 2).
    diff: differentiation matrix, shape ``(len(colloc), N + 1)``: derivative at the collocation
        points of the interpolating polynomial through the support values.
    bary: barycentric weights of the support points (for interpolation).
    """

    scheme: str
    degree: int
    points: np.ndarray
    colloc: np.ndarray
    weights: np.ndarray
    diff: np.ndarray
    bary: np.ndarray


def lgl_points_weights(n: int) -> tuple[np.ndarray, np.ndarray]:
    """LGL points (N + 1 of them) and weights ``2 / (N (N + 1) P_N(x)^2)`` for degree ``n >= 1``."""
    if n < 1:
        raise ValueError(f"LGL degree must be >= 1, got {n}")
    interior = roots_jacobi(n - 1, 1.0, 1.0)[0] if n > 1 else np.empty(0)
    x = np.concatenate(([-1.0], np.sort(interior), [1.0]))
    w = 2.0 / (n * (n + 1) * eval_legendre(n, x) ** 2)
    return x, w


def lgr_points_weights(n: int) -> tuple[np.ndarray, np.ndarray]:
    """LGR points (N of them, including -1) and their weights, for ``n >= 1`` points.

    Weights: ``2 / n^2`` at -1 and ``(1 - x) / (n^2 P_{n-1}(x)^2)`` elsewhere.
    """
    if n < 1:
        raise ValueError(f"LGR point count must be >= 1, got {n}")
    interior = roots_jacobi(n - 1, 0.0, 1.0)[0] if n > 1 else np.empty(0)
    x = np.concatenate(([-1.0], np.sort(interior)))
    w = (1.0 - x) / (n**2 * eval_legendre(n - 1, x) ** 2)
    w[0] = 2.0 / n**2
    return x, w


def barycentric_weights(x: np.ndarray) -> np.ndarray:
    """Barycentric weights ``1 / prod_{k != j} (x_j - x_k)``, normalised to max |w| = 1.

    Computed from log-magnitudes so that N in the hundreds neither over- nor underflows.
    """
    diffs = x[:, None] - x[None, :]
    np.fill_diagonal(diffs, 1.0)
    logmag = -np.sum(np.log(np.abs(diffs)), axis=1)
    sign = np.prod(np.sign(diffs), axis=1)
    return sign * np.exp(logmag - logmag.max())


def differentiation_matrix(x: np.ndarray, bary: np.ndarray | None = None) -> np.ndarray:
    """Square differentiation matrix of the interpolant through the points ``x``."""
    b = barycentric_weights(x) if bary is None else bary
    diffs = x[:, None] - x[None, :]
    np.fill_diagonal(diffs, 1.0)
    d = (b[None, :] / b[:, None]) / diffs
    np.fill_diagonal(d, 0.0)
    np.fill_diagonal(d, -d.sum(axis=1))
    return d


def interpolation_matrix(x: np.ndarray, bary: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Matrix ``M`` with ``M @ values(x) = interpolant(t)`` (barycentric formula of the 2nd kind)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    diffs = t[:, None] - x[None, :]
    exact = np.isclose(diffs, 0.0, rtol=0.0, atol=1e-15)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = bary[None, :] / diffs
    rows = np.any(exact, axis=1)
    c[rows] = exact[rows].astype(float)
    return c / c.sum(axis=1, keepdims=True)


@lru_cache(maxsize=256)
def collocation(scheme: str, degree: int) -> Collocation:
    """Reference-interval operators for ``scheme`` ('lgl' or 'lgr') and state degree ``degree``.

    Cached: the arrays are shared, do not modify them in place.
    """
    if scheme not in SCHEMES:
        raise ValueError(f"unknown collocation scheme {scheme!r}; expected one of {SCHEMES}")
    if degree < 1:
        raise ValueError(f"degree must be >= 1, got {degree}")
    if scheme == "lgl":
        points, weights = lgl_points_weights(degree)
        colloc = np.arange(degree + 1)
    else:
        radau, weights = lgr_points_weights(degree)
        points = np.concatenate((radau, [1.0]))
        colloc = np.arange(degree)
    bary = barycentric_weights(points)
    diff = differentiation_matrix(points, bary)[colloc, :]
    for arr in (points, colloc, weights, diff, bary):
        arr.setflags(write=False)
    return Collocation(scheme, degree, points, colloc, weights, diff, bary)
