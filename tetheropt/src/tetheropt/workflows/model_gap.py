"""The gap between the control model and the truth simulator under the same held tensions.

Both models start from the same control-model state and receive the same tension history,
held constant over each sample (zero-order hold): the control model as its nondimensional
tensions (:class:`tetheropt.tether.model.ChainModel`, DOP853 per sample), the truth
(:class:`tetheropt.sim.TruthSimulator`) as newtons to its winch. The gap is measured in the
mother's Hill frame, in metres, at every sample end: for each mass and for the payload (the
control model's payload is the exact circular orbit of :mod:`tetheropt.tether.geometry`).

With ``TruthConfig(gravity="linear", mother_mass_kg=inf)``, stiff lines and no beads, the two
are the same mechanics and the gap is integration error (the acceptance test); every other
truth option shows what the control model leaves out (``benchmarks/bench_truth.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..sim import (
    ActuatorErrors,
    SimStats,
    TruthConfig,
    TruthSimulator,
    TruthSystem,
    chain_to_hill,
    initial_state,
    measure,
)
from ..tether.geometry import evaluate as geometry_evaluate
from ..tether.model import ChainModel, mass_ratios
from .propagate import zoh_propagate


@dataclass(frozen=True)
class ModelGap:
    """Gap at the sample ends ``t_s`` (s, ``t = 0`` at the rendezvous crossing).

    ``mass_m`` (``samples + 1, n``): distance between the truth's and the control model's mass
    ``j`` (m); ``payload_m`` (``samples + 1``): the same for the payload's Hill position;
    ``chain_truth`` / ``chain_model`` (``samples + 1, 4 n``): both generalised states;
    ``stats``: the truth's integrator statistics; ``wall_s``: the truth's wall time (s).
    """

    t_s: np.ndarray
    mass_m: np.ndarray
    payload_m: np.ndarray
    chain_truth: np.ndarray
    chain_model: np.ndarray
    stats: SimStats
    wall_s: float

    def at(self, t_s: float) -> np.ndarray:
        """The mass gaps (m) at the sample end nearest to ``t_s``."""
        return self.mass_m[int(np.argmin(np.abs(self.t_s - t_s)))]


def control_model_zoh(system: TruthSystem, x0: np.ndarray, nu0: float, tensions: np.ndarray, dt_s: float) -> np.ndarray:
    """Control-model states at the sample ends (``K + 1, 4 n``) for nondimensional ``tensions``
    (``K, n``) held for ``dt_s`` seconds each, from ``x0`` at ``nu0``."""
    tensions = np.atleast_2d(np.asarray(tensions, dtype=float))
    breaks = nu0 + np.arange(tensions.shape[0] + 1) * (dt_s * system.omega)
    x, _ = zoh_propagate(ChainModel(system.n), mass_ratios(system.masses_kg), breaks, tensions.T, x0, breaks)
    return x.T


def model_gap(
    system: TruthSystem,
    config: TruthConfig,
    x0: np.ndarray,
    nu0: float,
    tensions: np.ndarray,
    dt_s: float,
    actuator: Optional[ActuatorErrors] = None,
) -> ModelGap:
    """Run both models under ``tensions`` (nondimensional, ``K, n``, ``u = T / (m_1 omega^2 L)``
    with the system's first mass) and return the gap; the truth runs in tension mode."""
    if config.reel_mode != "tension":
        raise ValueError("truth.reel_mode: the model gap is defined for tension commands ('tension')")
    tensions = np.atleast_2d(np.asarray(tensions, dtype=float))
    unit_n = system.masses_kg[0] * system.omega**2 * system.length_unit_m
    ref = control_model_zoh(system, x0, nu0, tensions, dt_s)
    sim = TruthSimulator(system, config, initial_state(system, config, x0, nu0, tensions[0] * unit_n), actuator)
    meas = [measure(sim.state)]
    for u in tensions:
        sim.step(u * unit_n, dt_s)
        meas.append(measure(sim.state))
    L, w, n = system.length_unit_m, system.omega, system.n
    t = np.array([m.t_s for m in meas])
    mass = np.array([np.linalg.norm(m.mass_position_m - chain_to_hill(x, n, L, w)[0], axis=1) for m, x in zip(meas, ref)])
    geo = geometry_evaluate(n, n, system.mother_radius_km / system.reference_length_km,
                            system.payload_radius_km / system.reference_length_km, w * t, ref.T)
    payload_model = np.vstack([geo["payload"] * L, np.zeros((1, t.size))]).T
    payload = np.linalg.norm(np.array([m.payload_position_m for m in meas]) - payload_model, axis=1)
    chain = np.array([m.chain_state(system) for m in meas])
    return ModelGap(t, mass, payload, chain, ref, sim.stats, sim.stats.wall_s)
