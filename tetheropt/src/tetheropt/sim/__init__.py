"""Truth simulator for closed-loop runs: an independent Cartesian model of the tether system.

It shares no equations with the control model (:mod:`tetheropt.tether.model`) and imports nothing
from the rest of :mod:`tetheropt`. Modules:

- :mod:`~tetheropt.sim.config`       :class:`TruthSystem` (orbits, masses, ``L``) and
                                      :class:`TruthConfig` (section ``[truth]``), validated
- :mod:`~tetheropt.sim.frames`       ECI / Hill frames, control-model coordinates <-> Hill (geometry)
- :mod:`~tetheropt.sim.dynamics`     the equations of motion (two-body / J2 / linear gravity,
                                      elastic sub-segments, winch), vectorised NumPy
- :mod:`~tetheropt.sim.simulator`    :class:`TruthSimulator` (``step(command, dt)``, zero-order
                                      hold), :class:`TruthState`, :func:`initial_state`, statistics
- :mod:`~tetheropt.sim.measure`      :func:`measure`: the controller's view (Hill frame, noise)
- :mod:`~tetheropt.sim.noise`        distributions, :class:`ActuatorErrors`, :class:`NavigationNoise`
- :mod:`~tetheropt.sim.uncertainty`  :class:`UncertaintyConfig` (section ``[uncertainty]``), :func:`draw`

Units: SI at every interface (m, m/s, s, kg, N, rad), time ``t = 0`` at the rendezvous crossing
(``nu = omega_s t``); the frames are defined in :mod:`tetheropt.sim.frames`.
"""

from .config import ConfigError, TruthConfig, TruthSystem
from .frames import chain_to_hill, eci_to_hill, hill_frame, hill_to_chain, hill_to_eci
from .measure import Measurement, hill_view, measure
from .noise import ActuatorErrors, NavigationNoise
from .simulator import (
    SimStats,
    SimulationBudgetError,
    SimulationError,
    StepRecord,
    TruthSimulator,
    TruthState,
    initial_state,
)
from .uncertainty import Realisation, UncertaintyConfig, draw

__all__ = [
    "ActuatorErrors",
    "ConfigError",
    "Measurement",
    "NavigationNoise",
    "Realisation",
    "SimStats",
    "SimulationBudgetError",
    "SimulationError",
    "StepRecord",
    "TruthConfig",
    "TruthSimulator",
    "TruthState",
    "TruthSystem",
    "UncertaintyConfig",
    "chain_to_hill",
    "draw",
    "eci_to_hill",
    "hill_frame",
    "hill_to_chain",
    "hill_to_eci",
    "hill_view",
    "initial_state",
    "measure",
]
