"""Open-loop replay: the plan's tensions, sample by sample, whatever is measured (the baseline)."""

from __future__ import annotations

import numpy as np

from .base import Controller, Estimate
from .plan import Plan


class OpenLoop(Controller):
    """Commands the plan's held tension of each sample (N); ignores the estimate."""

    name = "openloop"

    def reset(self, plan: Plan) -> None:
        super().reset(plan)
        self.tensions = plan.sample_tensions()

    def command(self, est: Estimate) -> np.ndarray:
        if self.plan is None:
            raise RuntimeError("reset(plan) before command()")
        k = min(est.k, self.tensions.shape[1] - 1)
        u, sat = self.saturate(self.tensions[:, k])
        self.diagnostics = {"saturated": sat, "status": "plan"}
        return u * self.unit_N
