"""Initial guess by propagating the chain with fixed segment lengths (as in the note).

The chain starts straight (seed Eq. 19) at the common angle ``guess.theta_rad`` with rate
``guess.theta_rate`` and the lengths of :meth:`Scenario.guess_lengths`, and is integrated over
the window with the tensions that hold every length constant (``Lambda'' = 0``, one linear
solve per evaluation, :attr:`ChainModel.hold_tensions`). The default start, vertical and at
rest, is the equilibrium, so the default guess is the chain hanging still with the capture mass
on the payload's orbit radius; other angles give a fixed-length libration.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..ocp.transcription import Guess
from .rendezvous import RendezvousProblem


def initial_state(problem: RendezvousProblem, theta: float | None = None, rate: float | None = None) -> np.ndarray:
    """Straight-chain state at the window start with the guess lengths and zero length rates."""
    sc, n = problem.scenario, problem.scenario.n
    th = sc.theta_rad if theta is None else theta
    dth = sc.theta_rate if rate is None else rate
    return np.concatenate([np.full(n, th), sc.guess_lengths(), np.full(n, dth), np.zeros(n)])


def fixed_length_guess(
    problem: RendezvousProblem, theta: float | None = None, rate: float | None = None
) -> Guess:
    """Propagate the fixed-length chain over the window (DOP853) and wrap it as a :class:`Guess`."""
    sc = problem.scenario
    x0 = initial_state(problem, theta, rate)
    sol = solve_ivp(
        problem.model.hold_rhs(problem.q),
        (sc.nu_start_rad, sc.nu_end_rad),
        x0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    if not sol.success:
        raise RuntimeError(f"fixed-length guess propagation failed: {sol.message}")
    hold, q = problem.model.hold_tensions, problem.q

    def states(t: np.ndarray) -> np.ndarray:
        return sol.sol(np.clip(t, sc.nu_start_rad, sc.nu_end_rad))

    def controls(t: np.ndarray) -> np.ndarray:
        xs = states(t)
        return np.column_stack([np.asarray(hold(xs[:, i], q)).ravel() for i in range(xs.shape[1])])

    return Guess(x=states, u=controls, p=q.copy())
