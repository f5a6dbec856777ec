"""Multi-interval meshes and the piecewise polynomials that live on them (NumPy only).

A mesh splits the normalised horizon ``s in [0, 1]`` (``t = t0 + s (tf - t0)``) into intervals
``[b_k, b_{k+1}]``, each with its own polynomial degree ``N_k`` and one collocation scheme.
States are continuous: consecutive intervals share their boundary support point, so the whole
mesh has ``sum(N_k) + 1`` state points. Controls belong to one interval and may jump between
intervals: LGL carries a control value at every one of its ``N_k + 1`` nodes (two values at a
shared boundary), LGR at its ``N_k`` collocation points.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .collocation import (
    SCHEMES,
    Collocation,
    barycentric_weights,
    collocation,
    interpolation_matrix,
)


@dataclass(frozen=True)
class Mesh:
    """Interval breaks on [0, 1], per-interval degrees, and the collocation scheme."""

    breaks: tuple[float, ...]
    degrees: tuple[int, ...]
    scheme: str = "lgl"

    def __post_init__(self) -> None:
        b = np.asarray(self.breaks, dtype=float)
        if self.scheme not in SCHEMES:
            raise ValueError(f"unknown scheme {self.scheme!r}; expected one of {SCHEMES}")
        if len(b) < 2 or b[0] != 0.0 or b[-1] != 1.0 or np.any(np.diff(b) <= 0):
            raise ValueError(f"mesh breaks must increase strictly from 0 to 1, got {self.breaks}")
        if len(self.degrees) != len(b) - 1:
            raise ValueError("need one degree per mesh interval")
        if min(self.degrees) < 1:
            raise ValueError(f"mesh degrees must be >= 1, got {self.degrees}")

    @classmethod
    def uniform(cls, intervals: int, degree: int, scheme: str = "lgl") -> "Mesh":
        """``intervals`` equal intervals of degree ``degree``."""
        if intervals < 1:
            raise ValueError(f"need at least one interval, got {intervals}")
        breaks = tuple(float(v) for v in np.linspace(0.0, 1.0, intervals + 1))
        return cls(breaks, (int(degree),) * intervals, scheme)

    @classmethod
    def commands(cls, commands: int, per_command: int, degree: int, scheme: str = "lgr") -> "Mesh":
        """``commands`` equal control intervals, each split into ``per_command`` equal mesh
        intervals of degree ``degree`` (a mesh for piecewise-constant or -linear controls)."""
        if commands < 1 or per_command < 1:
            raise ValueError(f"need at least one command and one interval per command, got {commands}, {per_command}")
        return cls.uniform(commands * per_command, degree, scheme)

    def with_breaks(self, extra: "tuple[float, ...] | list[float]", tol: float = 1e-12) -> "Mesh":
        """This mesh with the normalised times ``extra`` added as breaks (an interval containing
        one is split there; both parts keep its degree). Times at an existing break or outside
        (0, 1) are ignored."""
        breaks, degrees = list(self.breaks), list(self.degrees)
        for s in sorted(float(v) for v in extra):
            if not 0.0 < s < 1.0 or min(abs(b - s) for b in breaks) <= tol:
                continue
            k = int(np.searchsorted(breaks, s)) - 1
            breaks.insert(k + 1, s)
            degrees.insert(k + 1, degrees[k])
        return Mesh(tuple(breaks), tuple(degrees), self.scheme)

    @property
    def intervals(self) -> int:
        return len(self.degrees)

    @cached_property
    def _state_offsets(self) -> np.ndarray:
        return np.concatenate(([0], np.cumsum(self.degrees))).astype(int)

    @cached_property
    def _control_offsets(self) -> np.ndarray:
        counts = [self.n_control_points_in(k) for k in range(self.intervals)]
        return np.concatenate(([0], np.cumsum(counts))).astype(int)

    def ops(self, k: int) -> Collocation:
        """Reference operators of interval ``k``."""
        return collocation(self.scheme, self.degrees[k])

    @property
    def n_state_points(self) -> int:
        return int(sum(self.degrees)) + 1

    def state_slice(self, k: int) -> slice:
        """Columns of the global state matrix that belong to interval ``k`` (boundaries shared)."""
        start = int(self._state_offsets[k])
        return slice(start, start + self.degrees[k] + 1)

    def n_control_points_in(self, k: int) -> int:
        return self.degrees[k] + 1 if self.scheme == "lgl" else self.degrees[k]

    @property
    def n_control_points(self) -> int:
        """Collocation points of the whole mesh (the control points of polynomial controls)."""
        return int(self._control_offsets[-1])

    def control_slice(self, k: int) -> slice:
        """Collocation points of interval ``k`` in the mesh-wide order."""
        return slice(int(self._control_offsets[k]), int(self._control_offsets[k + 1]))

    def interval_points(self, k: int, support: np.ndarray) -> np.ndarray:
        """Map reference points ``support`` in [-1, 1] of interval ``k`` to ``s`` in [0, 1]."""
        a, b = self.breaks[k], self.breaks[k + 1]
        return a + (np.asarray(support) + 1.0) * 0.5 * (b - a)

    def state_points(self) -> np.ndarray:
        """Normalised positions ``s`` of the ``n_state_points`` state support points."""
        out = np.empty(self.n_state_points)
        for k in range(self.intervals):
            out[self.state_slice(k)] = self.interval_points(k, self.ops(k).points)
        return out

    def control_points(self) -> np.ndarray:
        """Normalised positions of the control points (LGL boundaries appear twice)."""
        return np.concatenate(
            [self.interval_points(k, self.ops(k).points[self.ops(k).colloc]) for k in range(self.intervals)]
        )

    def locate(self, s: np.ndarray) -> np.ndarray:
        """Interval index of each normalised time ``s`` (right end belongs to the last interval)."""
        idx = np.searchsorted(np.asarray(self.breaks), np.asarray(s, dtype=float), side="right") - 1
        return np.clip(idx, 0, self.intervals - 1)


def control_support(mesh: Mesh, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Reference points and barycentric weights of interval ``k``'s control polynomial."""
    ops = mesh.ops(k)
    pts = ops.points[ops.colloc]
    bary = ops.bary if mesh.scheme == "lgl" else barycentric_weights(pts)
    return pts, bary


def _piecewise(
    mesh: Mesh, s: np.ndarray, values: np.ndarray, controls: bool, interval: int | None = None
) -> np.ndarray:
    """Evaluate the per-interval interpolating polynomials of ``values`` at normalised times ``s``.

    ``interval`` forces every ``s`` onto that interval's polynomial (for integrating across it).
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    values = np.atleast_2d(values)
    out = np.empty((values.shape[0], s.size))
    which = mesh.locate(s) if interval is None else np.full(s.size, interval)
    for k in np.unique(which):
        sel = which == k
        a, b = mesh.breaks[k], mesh.breaks[k + 1]
        tau = 2.0 * (s[sel] - a) / (b - a) - 1.0
        if controls:
            pts, bary = control_support(mesh, k)
            cols = values[:, mesh.control_slice(k)]
        else:
            ops = mesh.ops(k)
            pts, bary = ops.points, ops.bary
            cols = values[:, mesh.state_slice(k)]
        out[:, sel] = cols @ interpolation_matrix(pts, bary, tau).T
    return out


def interpolate_states(mesh: Mesh, s: np.ndarray, x: np.ndarray) -> np.ndarray:
    """State polynomial (``x`` of shape ``(n_x, n_state_points)``) evaluated at normalised ``s``."""
    return _piecewise(mesh, s, x, controls=False)


def interpolate_controls(mesh: Mesh, s: np.ndarray, u: np.ndarray, interval: int | None = None) -> np.ndarray:
    """Control polynomial of each interval, as the transcription represents it, at ``s``.

    LGL: degree ``N_k`` through the ``N_k + 1`` nodes. LGR: degree ``N_k - 1`` through the ``N_k``
    collocation points (extrapolated to the interval's right end). At an interior break the
    value of the interval to the right is used, unless ``interval`` selects one polynomial.
    """
    return _piecewise(mesh, s, u, controls=True, interval=interval)
