"""Settings of the general method that applications expose as their own options.

This module has no heavy imports (no CasADi, no SciPy), so that a scenario layer can take
its defaults from here without loading the solver stack: :class:`RefineSettings` is the one
home of the mesh-refinement defaults (``tetheropt.tether.scenario`` reads its ``mesh.*``
defaults from it).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RefineSettings:
    """Tolerances and caps of :func:`tetheropt.ocp.refine.refine_mesh` (see that module).

    ``tol``: relative defect / local propagation error per interval; ``check_tol``: bound on
    the external check (the application's own unit; the tether uses metres); ``control_tol``:
    control-polynomial excursion outside the bounds, relative to the bound range; ``samples``:
    defect samples per node; ``rtol``/``atol``: DOP853 tolerances of the local propagation;
    ``time_budget_s``: wall-clock budget of the whole refinement (s), checked before each solve.
    """

    tol: float = 1e-4
    check_tol: float = 1.0
    max_iterations: int = 8
    max_intervals: int = 1000
    max_nodes: int = 5000
    min_degree: int = 4
    max_degree: int = 12
    samples: int = 4
    control_tol: float = 1e-3
    rtol: float = 1e-10
    atol: float = 1e-12
    time_budget_s: float = 180.0

    def __post_init__(self) -> None:
        if self.tol <= 0 or self.check_tol <= 0 or self.control_tol <= 0:
            raise ValueError("refinement tolerances must be positive")
        if not 2 <= self.min_degree <= self.max_degree:
            raise ValueError(f"need 2 <= min_degree <= max_degree, got {self.min_degree}, {self.max_degree}")
        if self.time_budget_s <= 0:
            raise ValueError("the refinement time budget must be positive")
        if self.max_iterations < 1 or self.max_intervals < 1 or self.max_nodes < 2:
            raise ValueError("refinement caps must be positive")
