"""The sampled-data rendezvous NLP behind the flyable plan and the receding-horizon controller.

Multiple shooting with zero-order-hold (ZOH) tension commands: the horizon starting at ``nu_0``
is cut into ``M`` intervals of lengths ``h_0 .. h_{M-1}`` (nondimensional time, *NLP
parameters*), the command vector ``u_i`` is held constant on each (so its bounds hold at every
instant: what the NLP optimises is what a sampled winch is commanded), the tensions follow the
commands through the winch's first-order lag ``tau`` (``T(t) = u_i + (T_i - u_i) exp(-(t -
t_i) / tau)``, exact; ``tau = 0``: ``T = u_i``), and the chain state is advanced by ``substeps``
classical RK4 steps of the control model (:class:`tetheropt.tether.model.ChainModel`, the one
CasADi source of the dynamics) under those tensions. Each node carries ``y_i = [x_i; T_i]``,
the chain state and the tensions at the node:

    minimise   COST_SCALE * ( sum_i |R_i|^2 + sum_i w_i |u_i - u_{i-1}|^2 )
    subject to y_{i+1} = E(y_i, u_i, t_i, h_i),   t_i = nu_0 + h_0 + ... + h_{i-1}
               u_lb <= u_i, T_i <= u_ub,  state bounds at every node,  path constraints at the nodes
               plan:  the scenario's initial conditions on x_0 (straight chain, Eq. 19 rates), T_0 = u_0
               MPC:   y_0 = the estimated state and the measured tensions (both bounds set to it)

``|R_i|^2`` is the RK4 quadrature (same stages as the state) of the rendezvous cost
``int |c(x) - p(t) - delta|^2 dnu`` over interval ``i``: ``R_i`` stacks the capture-point to
payload vectors at the RK4 stages, each weighted by the square root of its quadrature weight
(capture point ``c``, the payload's circular orbit ``p`` of :mod:`tetheropt.tether.geometry`,
``delta`` an estimated in-plane payload offset, a parameter; units of ``L``). The dynamics
carry an estimated constant disturbance ``d`` of the generalised accelerations
(``[theta''; Lambda''] += d``, ``2 n`` values, a parameter; zero for the plan): the offset-free
form of receding-horizon control (:class:`tetheropt.control.base.DisturbanceEstimator`). The
*environment* ``e = [delta; d; tau]`` is one parameter vector of ``3 + 2 n`` values. The move
penalty ``w_i`` weighs tension changes (``u_{-1}`` = the tension applied before the horizon, a
parameter; ``w_0 = 0`` for the plan).

**Derivatives: compiled interval functions.** Per interval, SX functions return ``E``, ``R``
and their Jacobians with respect to ``(y_i, u_i)`` (forward mode) and the interval's block of
the Hessian of the Lagrangian; they are compiled to C once per structure and cached on disk (:mod:`tetheropt.ocp.compiled`) and mapped over
the intervals, and the NLP's gradient, constraint Jacobian and Hessian are assembled from
them (custom ``grad_f`` / ``jac_g`` / ``hess_lag`` of :func:`casadi.nlpsol`). Measured on the
note's AM plan (90 intervals of 10 s, 4 substeps): the exact Hessian of the expanded NLP in
CasADi's virtual machine took 66 ms per evaluation, the compiled blocks 2.8 ms (the IPOPT
iterations are the same). ``hessian = "gauss-newton"`` replaces the blocks by ``2 J_R^T J_R``
(no dynamics curvature): cheaper but, measured on the same plan, 200+ iterations instead of 34.

**Built once.** ``nu_0``, the ``h_i``, ``u_{-1}``, the ``w_i`` and ``e`` are parameters and
the initial conditions are run-time bounds, so the receding-horizon controller re-solves the
same NLP from every sample without rebuilding it. Intervals of zero length are allowed: they
map ``x_i`` to itself at no cost and their tensions are pinned by the move penalty to their
predecessor's, which is how a horizon that runs into the window's end keeps the NLP's shape.

**Warm start.** :meth:`HorizonNLP.solve` takes a previous :class:`HorizonSolution` and
resamples its states, tensions and IPOPT multipliers onto the new grid
(:meth:`HorizonNLP.resample`; on a grid shifted by whole intervals, the classic shift).

Units: nondimensional throughout (time ``nu``, lengths in ``L``, tensions
``u = T / (m_1 omega^2 L)``), as in :mod:`tetheropt.tether.model`.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..ocp.compiled import compile_function
from ..ocp.signals import recording_signals
from ..tether.geometry import node_hill_expr, payload_hill_expr
from ..tether.rendezvous import COST_SCALE, U_SCALE, RendezvousProblem

#: IPOPT options of every horizon solve (merged under the caller's)
IPOPT_DEFAULTS = {
    "tol": 1e-8,
    "acceptable_tol": 1e-6,
    "acceptable_iter": 5,
    "max_iter": 200,
    "print_level": 0,
    "sb": "yes",
    "linear_solver": "mumps",
    "honor_original_bounds": "yes",
}

#: extra IPOPT options for a primal-dual warm start from a previous solution. Measured on a
#: re-solve of the note's AM plan 20 s into a closed-loop run (two-body truth: the state is
#: ~1 m off the prediction): mu_init 1e-8 138 iterations, 1e-6 39, 1e-4 45, 1e-3 31, 1e-2 31,
#: adaptive mu 40, primal point alone 45-55 (the model-consistent re-solves of a pure shift
#: take 8-15 at 1e-8)
IPOPT_WARM = {
    "warm_start_init_point": "yes",
    "mu_init": 1e-3,
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
}

#: statuses counted as a usable solution
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: Hessian choices of :class:`HorizonNLP`
HESSIANS = ("exact", "gauss-newton")


#: lag (nondimensional) below which the tensions follow their commands at once
NO_LAG = 1e-12

#: ratio of consecutive RK4 substeps within an interval: short steps first, where a command
#: change relaxes through the winch lag. Measured over a 10 s interval, 1 s lag, a 0 <-> 8 kN
#: command step against DOP853: 4 equal steps miss the chain's velocity by 373 mm/s, 10 equal
#: steps by 11 mm/s, 6 steps graded by 1.5 by 19 mm/s (1 % tension noise at 8 kN is 1.2 m/s
#: per 10 s sample); without a command change 6 graded steps agree to < 1 um
RK4_GRADING = 1.5


def substep_fractions(substeps: int) -> np.ndarray:
    """Fractions of an interval covered by its RK4 substeps (:data:`RK4_GRADING`, sum 1)."""
    f = RK4_GRADING ** np.arange(substeps)
    return f / f.sum()


def rk4_rendezvous_interval(problem: RendezvousProblem, substeps: int) -> ca.Function:
    """``F(y, u, t, h, e) -> (y_end, R)`` with ``y = [x; T]`` (chain state, tensions): the
    tensions relax from ``T`` towards the held command ``u`` with the lag ``tau = e[-1]``
    (exactly), the chain is advanced by ``substeps`` graded RK4 steps (:func:`substep_fractions`)
    under them and the acceleration
    disturbance ``d = e[2:-1]`` from ``(t, x)`` over ``h``; ``R`` (``2 x 4 substeps``, units of
    ``L`` times the square root of the quadrature weight) are the weighted stage residuals whose
    squared norm is the RK4 quadrature of ``|c - p - delta|^2`` over the interval
    (``delta = e[:2]``). Tensions unscaled (nondimensional)."""
    sc, model = problem.scenario, problem.model
    n = sc.n
    y, u, t, h = ca.SX.sym("y", 5 * n), ca.SX.sym("u", n), ca.SX.sym("t"), ca.SX.sym("h")
    e = ca.SX.sym("e", environment_size(n))
    delta, dist, tau = e[:2], ca.vertcat(ca.SX.zeros(2 * n), e[2 : 2 + 2 * n]), ca.fmax(e[-1], NO_LAG)
    x, T0 = y[: 4 * n], y[4 * n :]
    q_ratio = ca.DM(problem.q)

    def tension(s: ca.SX) -> ca.SX:
        # without a lag the tensions are the commands from the interval's first instant (the
        # exponential would hand the first RK4 stage the previous command)
        return ca.if_else(e[-1] > NO_LAG, u + (T0 - u) * ca.exp(-s / tau), u)

    def stage(xi: ca.SX, si: ca.SX) -> tuple[ca.SX, ca.SX]:
        c, _ = node_hill_expr(xi, n, sc.capture_node)
        p, _ = payload_hill_expr(t + si, sc.rs, sc.rp)
        return model.rhs(xi, tension(si), q_ratio) + dist, c - p - delta

    xk, res, si = x, [], ca.SX(0)
    for frac in substep_fractions(substeps):
        dt = h * float(frac)
        root = [ca.sqrt(dt * b / 6.0) for b in (1.0, 2.0, 2.0, 1.0)]
        k1, r1 = stage(xk, si)
        k2, r2 = stage(xk + 0.5 * dt * k1, si + 0.5 * dt)
        k3, r3 = stage(xk + 0.5 * dt * k2, si + 0.5 * dt)
        k4, r4 = stage(xk + dt * k3, si + dt)
        xk = xk + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        res += [root[0] * r1, root[1] * r2, root[2] * r3, root[3] * r4]
        si = si + dt
    return ca.Function("rendezvous_interval", [y, u, t, h, e], [ca.vertcat(xk, tension(h)), ca.vertcat(*res)],
                       ["y", "u", "t", "h", "e"], ["y_end", "R"])


def environment_size(n: int) -> int:
    """Entries of the environment vector ``e = [delta (2); d (2 n); tau (1)]`` of an ``n``-segment chain."""
    return 3 + 2 * n


def environment(n: int, payload_offset: np.ndarray | None = None, disturbance: np.ndarray | None = None,
                lag: float = 0.0) -> np.ndarray:
    """``e = [delta; d; tau]`` (zeros where not given; ``lag`` nondimensional)."""
    e = np.zeros(environment_size(n))
    if payload_offset is not None:
        e[:2] = np.asarray(payload_offset, dtype=float).ravel()
    if disturbance is not None:
        e[2 : 2 + 2 * n] = np.asarray(disturbance, dtype=float).ravel()
    e[-1] = float(lag)
    return e


def interval_sensitivities(F: ca.Function) -> ca.Function:
    """``(y, u, t, h, e) -> (y_end, R, dy_end/dz, dR/dz)`` with ``z = [y; u]`` (unscaled)."""
    x, u = ca.SX.sym("x", F.size1_in(0)), ca.SX.sym("u", F.size1_in(1))
    t, h, e = ca.SX.sym("t"), ca.SX.sym("h"), ca.SX.sym("e", F.size1_in(4))
    xe, R = F(x, u, t, h, e)
    z = ca.vertcat(x, u)
    return ca.Function(
        "rendezvous_interval_sens", [x, u, t, h, e], [xe, R, ca.jacobian(xe, z), ca.jacobian(R, z)],
        ["x", "u", "t", "h", "e"], ["x_end", "R", "J_x_end", "J_R"],
    )


def linearisation(F: ca.Function) -> ca.Function:
    """``(y, u, t, h, e) -> (y_end, dy_end/dy, dy_end/du, dy_end/dd)`` (``d = e[2:-1]``): the
    sample map's Jacobians for the LQR and the disturbance estimator (CasADi's virtual machine)."""
    y, u = ca.SX.sym("y", F.size1_in(0)), ca.SX.sym("u", F.size1_in(1))
    t, h, e = ca.SX.sym("t"), ca.SX.sym("h"), ca.SX.sym("e", F.size1_in(4))
    ye, _ = F(y, u, t, h, e)
    return ca.Function("rendezvous_linearisation", [y, u, t, h, e], [ye, ca.jacobian(ye, y), ca.jacobian(ye, u), ca.jacobian(ye, e)[:, 2:-1]],
                       ["y", "u", "t", "h", "e"], ["y_end", "A", "B", "G"])


def interval_hessian(F: ca.Function) -> ca.Function:
    """``(y, u, t, h, e, lam, sigma) -> d^2/dz^2 (sigma |R|^2 - lam^T y_end)``, ``z = [y; u]``
    (unscaled): one interval's block of the exact Hessian of the Lagrangian (continuity rows
    ``y_{i+1} - y_end`` with multipliers ``lam``, cost weight ``sigma``)."""
    x, u = ca.SX.sym("x", F.size1_in(0)), ca.SX.sym("u", F.size1_in(1))
    t, h, e = ca.SX.sym("t"), ca.SX.sym("h"), ca.SX.sym("e", F.size1_in(4))
    lam, sigma = ca.SX.sym("lam", F.size1_out(0)), ca.SX.sym("sigma")
    xe, R = F(x, u, t, h, e)
    z = ca.vertcat(x, u)
    H, _ = ca.hessian(sigma * ca.sumsqr(R) - ca.dot(lam, xe), z)
    return ca.Function("rendezvous_interval_hess", [x, u, t, h, e, lam, sigma], [H],
                       ["x", "u", "t", "h", "e", "lam", "sigma"], ["H"])


def compiled(fn: ca.Function, enabled: bool = True) -> tuple[ca.Function, str]:
    """``fn`` evaluated from compiled C, generated once per structure and cached on disk
    (:func:`tetheropt.ocp.compiled.compile_function`), and what happened; ``fn`` itself
    (CasADi's virtual machine, with a warning) when compilation is disabled or no compiler works."""
    if not enabled:
        return fn, "virtual machine (compilation disabled)"
    out, info = compile_function(fn)
    if not info.compiled:
        return fn, f"virtual machine ({info.reason})"
    how = "loaded from the cache" if info.cached else f"compiled in {info.compile_s:.1f} s"
    return out, f"compiled C ({' '.join(info.flags)}, {how})"


#: compiled interval functions of this process, by problem, substeps, Hessian and compile flag
_FUNCTIONS: dict[str, tuple] = {}


def interval_functions(problem: RendezvousProblem, substeps: int, hessian: str, compile: bool) -> tuple:
    """``(interval map (SX), sensitivities, Hessian block or None, how they are evaluated)``,
    built and compiled once per process for each problem and discretisation. The interval map
    stays symbolic: the NLP's value expressions are built on it (CasADi differentiates them when
    it creates the solver, which a compiled library cannot do); every derivative the solver
    evaluates comes from the compiled sensitivities and Hessian blocks."""
    key = json.dumps([problem.scenario.to_dict(), substeps, hessian, compile], sort_keys=True, default=str)
    if key not in _FUNCTIONS:
        F = rk4_rendezvous_interval(problem, substeps)
        interval = F
        sens, how = compiled(interval_sensitivities(F), compile)
        block = compiled(interval_hessian(F), compile)[0] if hessian == "exact" else None
        _FUNCTIONS[key] = (interval, sens, block, how)
    return _FUNCTIONS[key]


@dataclass
class HorizonSolution:
    """One solve of a :class:`HorizonNLP` (nondimensional).

    ``t`` (M + 1) node times; ``x`` (5 n, M + 1) the node states ``[chain state; tensions]``;
    ``u`` (n, M) the held tension commands; ``h`` the interval lengths; ``cost`` the rendezvous part of the objective
    (``L^2`` rad) and ``move_cost`` the move penalty; ``success`` when IPOPT's status is one of
    :data:`ACCEPTED` and the point is finite; ``wall_s`` the wall time of the solver call;
    ``raw`` the scaled primal and dual vectors (for warm starts).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    h: np.ndarray
    cost: float
    move_cost: float
    success: bool
    status: str
    iterations: int
    wall_s: float
    raw: dict = field(default_factory=dict, repr=False)


def node_scale(n: int) -> np.ndarray:
    """NLP scaling of a node state ``y = [x; T]``: 1 for the chain, ``U_SCALE`` for the tensions."""
    return np.concatenate([np.ones(4 * n), np.full(n, U_SCALE)])


def solution_from_raw(t: np.ndarray, raw: dict[str, np.ndarray], n: int, status: str = "loaded") -> HorizonSolution:
    """A :class:`HorizonSolution` (for warm starts) of an ``n``-segment NLP from its node times
    and saved scaled primal and dual vectors (``raw``: ``w``, ``lam_x``, ``lam_g``)."""
    t = np.asarray(t, dtype=float)
    ny, nu = 5 * n, n
    M, s = t.size - 1, ny + nu
    w = np.asarray(raw["w"], dtype=float)
    body = w[: M * s].reshape(M, s)
    y = np.concatenate([body[:, :ny].T, w[M * s :, None]], axis=1) * node_scale(n)[:, None]
    return HorizonSolution(
        t=t, x=y, u=body[:, ny:].T * U_SCALE, h=np.diff(t), cost=float("nan"), move_cost=float("nan"), success=True,
        status=status, iterations=0, wall_s=0.0, raw={k: np.asarray(raw[k], dtype=float) for k in ("w", "lam_x", "lam_g")},
    )


class HorizonNLP:
    """The ZOH multiple-shooting NLP of the rendezvous problem with ``intervals`` intervals.

    ``problem``: the rendezvous OCP of a scenario (bounds, model, capture mass, payload);
    ``substeps``: RK4 steps per interval; ``ipopt``: options merged over :data:`IPOPT_DEFAULTS`
    for every solve, ``warm_ipopt`` over :data:`IPOPT_WARM` for the warm-started ones (two
    IPOPT instances of the same NLP: CasADi fixes a solver's options when it is created);
    ``compile``: evaluate the interval functions from compiled C (see :func:`compiled`);
    ``hessian``: ``"exact"`` (per-interval blocks of the exact Hessian of the Lagrangian) or
    ``"gauss-newton"`` (see the module docstring).
    """

    def __init__(
        self,
        problem: RendezvousProblem,
        intervals: int,
        substeps: int = 4,
        ipopt: dict | None = None,
        warm_ipopt: dict | None = None,
        compile: bool = True,
        hessian: str = "exact",
    ) -> None:
        if hessian not in HESSIANS:
            raise ValueError(f"hessian: must be one of {list(HESSIANS)}, got {hessian!r}")
        if isinstance(intervals, bool) or not isinstance(intervals, int) or intervals < 1:
            raise ValueError(f"intervals: need an integer >= 1, got {intervals!r}")
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps: need an integer >= 1, got {substeps!r}")
        self.problem, self.M, self.substeps = problem, intervals, substeps
        self.n = problem.scenario.n
        self.nx, self.ny, self.nu = 4 * self.n, 5 * self.n, self.n
        self.stage = self.ny + self.nu
        self.ipopt = {**IPOPT_DEFAULTS, **(ipopt or {})}
        self.warm_ipopt = {**self.ipopt, **IPOPT_WARM, **(warm_ipopt or {})}
        start = time.perf_counter()
        self.hessian = hessian
        self.interval, self.sensitivities, self.hessian_block, self.evaluation = interval_functions(problem, substeps, hessian, compile)
        self.compile_s = time.perf_counter() - start
        start = time.perf_counter()
        self._build()
        self.setup_s = time.perf_counter() - start
        self._solvers: dict[str, ca.Function] = {}

    # ------------------------------------------------------------------ build
    def _build(self) -> None:
        pb, M, nx, ny, nu = self.problem, self.M, self.nx, self.ny, self.nu
        ocp = pb.ocp
        fns = ocp.functions
        nz, nr = self.stage, int(self.interval.size1_out(1))
        ysc = node_scale(self.n)
        # parameters: nu0, h (M), u_prev (nu), w (M), e = [delta; d; tau] (3 + 2 n)
        par = ca.MX.sym("par", 1 + M + nu + M + environment_size(self.n))
        nu0, h = par[0], par[1 : 1 + M]
        u_prev = par[1 + M : 1 + M + nu]
        wmove = par[1 + M + nu : 1 + 2 * M + nu]
        env = par[1 + 2 * M + nu :]
        Ys = [ca.MX.sym(f"y{i}", ny) for i in range(M + 1)]  # scaled node states [x; T / U_SCALE]
        Us = [ca.MX.sym(f"u{i}", nu) for i in range(M)]  # scaled commands, u = U_SCALE * us
        Y = [ca.DM(ysc) * v for v in Ys]
        X = [v[:nx] for v in Y]
        U = [U_SCALE * v for v in Us]
        t = [nu0]
        for i in range(M):
            t.append(t[-1] + h[i])
        args = (ca.horzcat(*Y[:-1]), ca.horzcat(*U), ca.horzcat(*t[:-1]), h.T, ca.repmat(env, 1, M))
        wv = []
        for i in range(M):
            wv += [Ys[i], Us[i]]
        wv.append(Ys[M])
        w = ca.vertcat(*wv)
        inv = ca.DM(1.0 / ysc)

        # --- the exact NLP (values): continuity, path, boundary, T_0 = u_0; least squares + moves
        ye, R = self.interval.map(M)(*args)
        moves = [wmove[0] * ca.sumsqr(U[0] - u_prev)] + [wmove[i] * ca.sumsqr(U[i] - U[i - 1]) for i in range(1, M)]
        move = ca.sum1(ca.vertcat(*moves))
        cost = ca.sumsqr(R)

        g, lbg, ubg = [], [], []
        path_rows: list[ca.MX] = []
        row = 0
        has_path = "h" in fns
        n_path = int(ocp.bounds["h"][0].size) if has_path else 0
        for i in range(M):
            g.append(Ys[i + 1] - inv * ye[:, i])
            row += ny
            lbg.append(np.zeros(ny))
            ubg.append(np.zeros(ny))
            if has_path:
                e = fns["h"](X[i], U[i], ocp.bounds["p"][0], t[i])
                g.append(e)
                path_rows.append(e)
                lbg.append(ocp.bounds["h"][0])
                ubg.append(ocp.bounds["h"][1])
                row += n_path
        if has_path:
            e = fns["h"](X[M], U[M - 1], ocp.bounds["p"][0], t[M])
            g.append(e)
            path_rows.append(e)
            lbg.append(ocp.bounds["h"][0])
            ubg.append(ocp.bounds["h"][1])
            row += n_path
        self._n_stage_g = ny + n_path
        tail: list[ca.MX] = []  # rows on the initial and final nodes only (linear)
        self._boundary = slice(row, row)
        if "b" in fns:
            b = fns["b"](X[0], X[M], ocp.bounds["p"][0], nu0, t[M])
            tail.append(b)
            lbg.append(ocp.bounds["b"][0])
            ubg.append(ocp.bounds["b"][1])
            self._boundary = slice(row, row + int(b.shape[0]))
            row += int(b.shape[0])
        tail.append(Ys[0][nx:] - Us[0])  # the plan starts with its tensions at the first command
        lbg.append(np.zeros(nu))
        ubg.append(np.zeros(nu))
        self._start_tension = slice(row, row + nu)
        g += tail
        G = ca.vertcat(*g)
        f = COST_SCALE * (cost + move)
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)

        # --- derivatives from the compiled interval functions (see the module docstring)
        sens = self.sensitivities.map(M)(*args)
        S = [ca.MX.sym(f"S{i}", ny, nz) for i in range(M)]  # dy_end/dz_i (unscaled z)
        JR = [ca.MX.sym(f"JR{i}", nr, nz) for i in range(M)]
        Rs = [ca.MX.sym(f"R{i}", nr) for i in range(M)]
        # z_i = [y_i; us_i] in NLP variables; d z_unscaled / d z_nlp = diag(ysc, U_SCALE)
        zscale = ca.DM(np.concatenate([ysc, np.full(nu, U_SCALE)]))
        Z = [ca.vertcat(Ys[i], Us[i]) for i in range(M)]
        lin_g = []
        for i in range(M):
            lin_g.append(Ys[i + 1] - inv * ca.mtimes(S[i], zscale * Z[i]))
            if has_path:
                lin_g.append(path_rows[i])
        if has_path:
            lin_g.append(path_rows[M])
        lin_g += tail
        jac = ca.jacobian(ca.vertcat(*lin_g), w)
        lin_cost = sum(2.0 * ca.dot(Rs[i], ca.mtimes(JR[i], zscale * Z[i])) for i in range(M))
        grad = COST_SCALE * (ca.gradient(lin_cost, w) + ca.gradient(move, w))
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", G.shape[0])
        if self.hessian == "exact":
            Hb = [ca.MX.sym(f"H{i}", nz, nz) for i in range(M)]  # exact blocks, unscaled z, incl. COST_SCALE
            quad = sum(0.5 * ca.bilin(Hb[i], zscale * Z[i], zscale * Z[i]) for i in range(M))
            lag = lam_f * COST_SCALE * move + quad
        else:
            Hb = []
            lag = lam_f * COST_SCALE * (move + sum(ca.sumsqr(ca.mtimes(JR[i], zscale * Z[i])) for i in range(M)))
        if "b" in fns:  # boundary and path rows: their own exact curvature (they carry no dynamics)
            lag = lag + ca.dot(lam_g[self._boundary], tail[0])
        for i in range(M + 1 if has_path else 0):
            start = i * (ny + n_path) + (ny if i < M else 0)
            lag = lag + ca.dot(lam_g[start : start + n_path], path_rows[i])
        hess = ca.triu(ca.hessian(lag, w)[0])
        split = [ca.horzsplit(sens[k], [j * c for j in range(M + 1)]) for k, c in ((1, 1), (2, nz), (3, nz))]
        subs_R, subs_S, subs_JR = split
        # the assembly is linear algebra on symbols: expanded to SX it evaluates ~3x faster
        jac_fun = ca.Function("jac_parts", [w, par, *S], [jac]).expand()
        grad_fun = ca.Function("grad_parts", [w, par, *Rs, *JR], [grad]).expand()
        if self.hessian == "exact":
            hess_fun = ca.Function("hess_parts", [w, par, lam_f, lam_g, *Hb], [hess]).expand()
            lam_cont = ca.horzcat(*[inv * lam_g[i * (ny + n_path) : i * (ny + n_path) + ny] for i in range(M)])
            blocks = self.hessian_block.map(M)(*args, lam_cont, lam_f * COST_SCALE)
            hess_in = ca.horzsplit(blocks, [j * nz for j in range(M + 1)])
        else:
            hess_fun = ca.Function("hess_parts", [w, par, lam_f, lam_g, *JR], [hess]).expand()
            hess_in = subs_JR
        self.jac_g = ca.Function("horizon_jac_g", [w, par], [G, jac_fun(w, par, *subs_S)], ["x", "p"], ["g", "jac_g_x"])
        self.grad_f = ca.Function("horizon_grad_f", [w, par], [f, grad_fun(w, par, *subs_R, *subs_JR)], ["x", "p"], ["f", "grad_f_x"])
        self.hess_lag = ca.Function("horizon_hess_lag", [w, par, lam_f, lam_g], [hess_fun(w, par, lam_f, lam_g, *hess_in)],
                                    ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        self._nlp = {"x": w, "p": par, "f": f, "g": G}
        self.parts = ca.Function("parts", [w, par], [cost, move])
        self.n_w, self.n_g = int(w.numel()), int(self._lbg.size)
        xl, xu = ocp.bounds["x"]
        ul, uu = ocp.bounds["u"][0] / U_SCALE, ocp.bounds["u"][1] / U_SCALE
        yl, yu = np.concatenate([xl, ul]), np.concatenate([xu, uu])
        lo, hi = [], []
        for i in range(M):
            lo += [yl, ul]
            hi += [yu, uu]
        lo.append(yl)
        hi.append(yu)
        self._lbw, self._ubw = np.concatenate(lo), np.concatenate(hi)

    def invalidate(self, kind: str) -> None:
        """Drop the IPOPT instance ``kind`` (rebuilt with the current options on next use)."""
        self._solvers.pop(kind, None)

    def solver_for(self, kind: str) -> ca.Function:
        """The IPOPT instance for ``"cold"`` or ``"warm"`` solves (built on first use)."""
        if kind not in self._solvers:
            ipopt = self.ipopt if kind == "cold" else self.warm_ipopt
            opts = {"ipopt": ipopt, "print_time": False, "calc_lam_p": False,
                    "grad_f": self.grad_f, "jac_g": self.jac_g, "hess_lag": self.hess_lag}
            self._solvers[kind] = ca.nlpsol(f"horizon_{kind}", "ipopt", self._nlp, opts)
        return self._solvers[kind]

    # ------------------------------------------------------------------ layout
    def pack(self, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Scaled NLP vector from node states ``y`` (5 n, M + 1) and commands ``u`` (n, M)."""
        ys = np.asarray(y, dtype=float) / node_scale(self.n)[:, None]
        blocks = []
        for i in range(self.M):
            blocks += [ys[:, i], u[:, i] / U_SCALE]
        blocks.append(ys[:, self.M])
        return np.concatenate(blocks)

    def unpack(self, wv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(y (5 n, M + 1), u (n, M))`` from a scaled NLP vector."""
        sol = solution_from_raw(np.zeros(self.M + 1), {"w": wv, "lam_x": wv, "lam_g": wv}, self.n)
        return sol.x, sol.u

    def resample(self, prev: HorizonSolution, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A primal-dual starting point on the node times ``t`` (M + 1) from the solution
        ``prev`` (of this NLP or of another :class:`HorizonNLP` of the same problem).

        Node ``j`` takes ``prev``'s state at ``t_j``: the node's value where the grids share a
        node, else ``prev``'s trajectory (its held tension from the node before, integrated by
        the interval map); interval ``j`` takes the tension, and stage ``j`` the multipliers, of
        the ``prev`` interval containing ``t_j`` (times beyond ``prev``'s end: its last ones).
        On a grid shifted by whole intervals this is the classic shifted warm start."""
        ny, M = self.ny, self.M
        Mp = prev.u.shape[1]
        tol = 1e-9 * max(1.0, float(np.max(np.abs(prev.t))))
        x = np.empty((ny, M + 1))
        idx = np.clip(np.searchsorted(prev.t, t + tol, side="right") - 1, 0, Mp - 1)
        for j, (tj, i) in enumerate(zip(t, idx)):
            if tj >= prev.t[-1] - tol:
                x[:, j] = prev.x[:, -1]
            elif abs(tj - prev.t[i]) <= tol:
                x[:, j] = prev.x[:, i]
            else:
                out = self.interval(prev.x[:, i], prev.u[:, i], prev.t[i], tj - prev.t[i], prev.raw.get("env", environment(self.n)))
                x[:, j] = np.asarray(out[0]).ravel()
        u = prev.u[:, idx[:M]]
        sp, gp = self.stage, self._n_stage_g
        lam_x, lam_g = prev.raw["lam_x"], prev.raw["lam_g"]
        lx_stage = lam_x[: Mp * sp].reshape(Mp, sp)[idx[:M]].ravel()
        lx = np.concatenate([lx_stage, lam_x[Mp * sp :]])
        lg_stage = lam_g[: Mp * gp].reshape(Mp, gp)[idx[:M]].ravel()
        lg = np.concatenate([lg_stage, lam_g[Mp * gp :]])
        return self.pack(x, u), lx, lg

    # ------------------------------------------------------------------ solve
    def solve(
        self,
        nu0: float,
        h: np.ndarray,
        *,
        x0: np.ndarray | None = None,
        guess: tuple[np.ndarray, np.ndarray] | None = None,
        warm: HorizonSolution | None = None,
        u_prev: np.ndarray | None = None,
        move_weight: np.ndarray | None = None,
        env: np.ndarray | None = None,
    ) -> HorizonSolution:
        """Solve from ``nu0`` over the interval lengths ``h`` (nondimensional, ``M`` values >= 0).

        ``x0``: fix the initial node state ``[chain state; tensions]`` (MPC); ``None`` = the
        scenario's initial conditions and ``T_0 = u_0`` (plan). Start from
        ``guess = (y (5 n, M + 1), u (n, M))`` or from ``warm``, a previous solution
        resampled onto the new grid, primal and dual (:meth:`resample`). ``u_prev`` / ``move_weight``
        (``M`` values, nondimensional per ``u^2``) / ``env`` (:func:`environment`: payload offset
        and acceleration disturbance) are the parameters described in the module docstring
        (defaults: none, zero, zero).
        Never raises on a solver failure (see ``success``)."""
        M, nx, ny, nu = self.M, self.nx, self.ny, self.nu
        h = np.asarray(h, dtype=float).ravel()
        if h.shape != (M,) or np.any(h < 0) or not np.all(np.isfinite(h)):
            raise ValueError(f"h: expected {M} finite interval lengths >= 0")
        wgt = np.zeros(M) if move_weight is None else np.asarray(move_weight, dtype=float).ravel()
        up = np.zeros(nu) if u_prev is None else np.asarray(u_prev, dtype=float).ravel()
        ev = environment(self.n) if env is None else np.asarray(env, dtype=float).ravel()
        if ev.shape != (environment_size(self.n),):
            raise ValueError(f"env: expected {environment_size(self.n)} values (payload offset, disturbance, lag)")
        par = np.concatenate([[float(nu0)], h, up, wgt, ev])
        lbw, ubw = self._lbw.copy(), self._ubw.copy()
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        ocp = self.problem.ocp
        if x0 is None:
            lbw[:nx] = np.maximum(lbw[:nx], ocp.bounds["x0"][0])
            ubw[:nx] = np.minimum(ubw[:nx], ocp.bounds["x0"][1])
        else:
            x0 = np.asarray(x0, dtype=float).ravel()
            if x0.shape != (ny,) or not np.all(np.isfinite(x0)):
                raise ValueError(f"x0: expected {ny} finite values (chain state and tensions)")
            lbw[:ny] = ubw[:ny] = x0 / node_scale(self.n)
            lbg[self._boundary], ubg[self._boundary] = -np.inf, np.inf  # the original start's conditions
            lbg[self._start_tension], ubg[self._start_tension] = -np.inf, np.inf
        args = {"p": par, "lbx": lbw, "ubx": ubw, "lbg": lbg, "ubg": ubg}
        t = float(nu0) + np.concatenate([[0.0], np.cumsum(h)])
        if warm is not None:
            w0, args["lam_x0"], args["lam_g0"] = self.resample(warm, t)
        elif guess is not None:
            w0 = self.pack(np.asarray(guess[0], dtype=float), np.asarray(guess[1], dtype=float))
        else:
            raise ValueError("need a guess or a warm start")
        if x0 is not None:
            w0[:ny] = x0 / node_scale(self.n)
        args["x0"] = np.clip(w0, lbw, ubw)
        solver = self.solver_for("warm" if warm is not None else "cold")
        start = time.perf_counter()
        try:
            with recording_signals():  # Ctrl-C during IPOPT is raised when it returns
                sol = solver(**args)
            stats = solver.stats()
        except RuntimeError as exc:  # CasADi raises on evaluation errors
            return self._failed(nu0, h, f"error: {exc}", time.perf_counter() - start)
        wall = time.perf_counter() - start
        wv = np.asarray(sol["x"]).ravel()
        x, u = self.unpack(wv)
        cost, move = (float(v) for v in self.parts(wv, par))
        status = str(stats.get("return_status", "unknown"))
        ok = status in ACCEPTED and bool(np.all(np.isfinite(wv))) and math.isfinite(cost)
        return HorizonSolution(
            t=t, x=x, u=u, h=h.copy(), cost=cost, move_cost=move, success=ok, status=status,
            iterations=int(stats.get("iter_count", -1)), wall_s=wall,
            raw={"w": wv, "lam_x": np.asarray(sol["lam_x"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel(), "env": ev},
        )

    def _failed(self, nu0: float, h: np.ndarray, status: str, wall: float) -> HorizonSolution:
        M = self.M
        return HorizonSolution(
            t=float(nu0) + np.concatenate([[0.0], np.cumsum(h)]),
            x=np.full((self.ny, M + 1), np.nan), u=np.full((self.nu, M), np.nan), h=h.copy(),
            cost=float("nan"), move_cost=float("nan"), success=False, status=status, iterations=-1, wall_s=wall,
        )
