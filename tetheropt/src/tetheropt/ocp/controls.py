"""Control representations of the transcription: how the NLP's control variables become u(t).

Three representations, swappable at transcription time (in the spirit of Dymos' swappable
transcriptions and rockit's piecewise-constant controls):

* ``"polynomial"``: on each mesh interval the Lagrange polynomial through the control values at
  the interval's collocation points (the classic Legendre pseudospectral control; LGL or LGR).
  The bounds hold at the collocation points only: between them the polynomial of a
  bound-riding (bang-bang) control swings outside its bounds, and what the dynamics "saw" at
  the nodes is not a control that can be applied in between.
* ``"constant"`` (zero-order hold): one value per control interval, held over the interval.
* ``"linear"`` (first-order hold): values at the control breaks, linear in time in between
  (continuous).

The control grid (``breaks``, normalised ``s in [0, 1]``) is a subset of the mesh breaks, so
a control interval holds one or more mesh intervals; mesh refinement may split mesh intervals
without changing the control grid (the command rate). For ``"constant"`` and ``"linear"`` the
bounds on the NLP variables are the control bounds *everywhere* (a constant, or a linear
function between two bounded values, stays within them), and the dynamics at every
collocation point see exactly the control that is applied between the points, so a
propagation of the same function reproduces the collocated trajectory up to the collocation
error. Both need LGR collocation: LGL collocates both ends of every interval while the
intervals share their boundary states, so with fewer control values than nodes the defect
equations outnumber the unknowns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .mesh import Mesh, interpolate_controls

KINDS = ("polynomial", "constant", "linear")

#: tolerance (normalised time) for matching control breaks to mesh breaks
BREAK_TOL = 1e-12


@dataclass(frozen=True)
class ControlGrid:
    """A control representation and, for ``"constant"``/``"linear"``, its control grid.

    ``breaks``: increasing normalised times from 0 to 1, each one a mesh break; ``None`` means
    the mesh breaks (one control interval per mesh interval). :meth:`resolve` fixes them.
    """

    kind: str = "polynomial"
    breaks: Optional[tuple[float, ...]] = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown control representation {self.kind!r}; expected one of {KINDS}")
        if self.breaks is not None:
            b = np.asarray(self.breaks, dtype=float)
            if len(b) < 2 or b[0] != 0.0 or b[-1] != 1.0 or np.any(np.diff(b) <= 0):
                raise ValueError(f"control breaks must increase strictly from 0 to 1, got {self.breaks}")

    @property
    def bounded(self) -> bool:
        """True if bounds on the NLP's control variables bound the control at every instant."""
        return self.kind != "polynomial"

    def resolve(self, mesh: Mesh) -> "ControlGrid":
        """This grid with explicit breaks, checked against ``mesh`` (ValueError if incompatible)."""
        if self.kind == "polynomial":
            return self
        if mesh.scheme != "lgr":
            raise ValueError(
                f"{self.kind} controls need LGR collocation (mesh scheme {mesh.scheme!r}): LGL collocates both "
                "ends of every interval and consecutive intervals share their boundary states, so with one "
                "control value per interval there are more defect equations than unknowns"
            )
        breaks = tuple(mesh.breaks) if self.breaks is None else tuple(self.breaks)
        mb = np.asarray(mesh.breaks)
        for b in breaks:
            if np.min(np.abs(mb - b)) > BREAK_TOL:
                raise ValueError(f"control break {b} is not a mesh break; the control grid must be a subset of the mesh")
        return ControlGrid(self.kind, breaks)

    # ------------------------------------------------------------------ layout
    def _grid(self) -> np.ndarray:
        if self.breaks is None:
            raise ValueError("control grid not resolved against a mesh (call resolve(mesh))")
        return np.asarray(self.breaks, dtype=float)

    @property
    def intervals(self) -> int:
        """Number of control intervals (``constant``/``linear``)."""
        return len(self._grid()) - 1

    def n_params(self, mesh: Mesh) -> int:
        """Number of control values per control component in the NLP."""
        if self.kind == "polynomial":
            return mesh.n_control_points
        return self.intervals + (1 if self.kind == "linear" else 0)

    def param_points(self, mesh: Mesh) -> np.ndarray:
        """Normalised time of each control value: the collocation points (polynomial), the start
        of each control interval (constant: the command instants) or the breaks (linear)."""
        if self.kind == "polynomial":
            return mesh.control_points()
        b = self._grid()
        return b[:-1].copy() if self.kind == "constant" else b.copy()

    def guess_points(self, mesh: Mesh) -> np.ndarray:
        """Where a guess is sampled for the control values (constant: interval midpoints)."""
        if self.kind == "constant":
            b = self._grid()
            return 0.5 * (b[:-1] + b[1:])
        return self.param_points(mesh)

    def interval_of_mesh(self, mesh: Mesh) -> np.ndarray:
        """Control interval holding each mesh interval."""
        b = self._grid()
        mids = 0.5 * (np.asarray(mesh.breaks[:-1]) + np.asarray(mesh.breaks[1:]))
        return np.clip(np.searchsorted(b, mids, side="right") - 1, 0, len(b) - 2)

    def expansion(self, mesh: Mesh) -> np.ndarray:
        """Matrix ``E`` (``n_params x mesh.n_control_points``): the control values at every
        collocation point (mesh order) are ``params @ E``. Identity for ``polynomial``."""
        n = mesh.n_control_points
        if self.kind == "polynomial":
            return np.eye(n)
        s = mesh.control_points()
        e = np.zeros((self.n_params(mesh), n))
        which = self.interval_of_mesh(mesh)
        b = self._grid()
        for k in range(mesh.intervals):
            sl = mesh.control_slice(k)
            c = which[k]
            if self.kind == "constant":
                e[c, sl] = 1.0
            else:
                r = (s[sl] - b[c]) / (b[c + 1] - b[c])
                e[c, sl] = 1.0 - r
                e[c + 1, sl] = r
        return e

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, mesh: Mesh, s: np.ndarray, params: np.ndarray, interval: Optional[int] = None) -> np.ndarray:
        """The control at normalised times ``s`` (shape ``(n_u, len(s))``), as represented.

        ``interval`` (a mesh interval) evaluates that interval's piece everywhere, for integrating
        across it; by default each time uses the piece containing it (the right one at a break).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        params = np.atleast_2d(params)
        if self.kind == "polynomial":
            return interpolate_controls(mesh, s, params, interval)
        b = self._grid()
        if interval is None:
            c = np.clip(np.searchsorted(b, s, side="right") - 1, 0, len(b) - 2)
        else:
            mid = 0.5 * (mesh.breaks[interval] + mesh.breaks[interval + 1])
            c = np.full(s.size, min(max(int(np.searchsorted(b, mid, side="right")) - 1, 0), len(b) - 2))
        if self.kind == "constant":
            return params[:, c]
        r = (s - b[c]) / (b[c + 1] - b[c])
        return params[:, c] * (1.0 - r) + params[:, c + 1] * r

    def extremes(self, mesh: Mesh, params: np.ndarray, samples: int = 20) -> tuple[np.ndarray, np.ndarray]:
        """Smallest and largest value of each control component over the whole horizon.

        Exact for ``constant`` and ``linear`` (the extremes are control values); for
        ``polynomial`` sampled at ``samples`` points per collocation point of every interval.
        """
        params = np.atleast_2d(params)
        if self.kind != "polynomial":
            return params.min(axis=1), params.max(axis=1)
        lo, hi = params.min(axis=1), params.max(axis=1)
        for k in range(mesh.intervals):
            a, b = mesh.breaks[k], mesh.breaks[k + 1]
            s = np.linspace(a, b, samples * mesh.n_control_points_in(k) + 1)
            u = interpolate_controls(mesh, s, params, interval=k)
            lo, hi = np.minimum(lo, u.min(axis=1)), np.maximum(hi, u.max(axis=1))
        return lo, hi

    def to_dict(self) -> dict:
        return {"kind": self.kind, "breaks": None if self.breaks is None else list(self.breaks)}

    @classmethod
    def from_dict(cls, data: Optional[dict]) -> "ControlGrid":
        if not data:
            return cls()
        breaks = data.get("breaks")
        return cls(str(data.get("kind", "polynomial")), None if breaks is None else tuple(float(v) for v in breaks))
