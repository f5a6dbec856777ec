"""Direct multiple shooting of an :class:`OptimalControlProblem` with piecewise-constant controls.

The horizon ``[t0, tf]`` is split into ``K`` intervals at normalised breaks ``s_0 = 0 < s_1 <
... < s_K = 1`` (``t_k = t0 + s_k (tf - t0)``). On interval ``k`` the control is held at the
value ``u_k`` (zero-order hold), so control bounds ``u_lb <= u_k <= u_ub`` hold at *every
instant* by construction: what the NLP optimises is exactly what a sampled actuator applies.
The state is advanced over each interval by ``M`` classical Runge-Kutta (RK4) substeps, with
the running cost integrated alongside as a quadrature state (same stages), giving the interval
map ``(x_{k+1}, q_k) = F(x_k, u_k, p, t_k, h_k)``. ``F`` is one CasADi ``SX`` Function, mapped
over the ``K`` intervals. The NLP is

    minimise    cost_scale * (sum_k q_k + E(x_0, x_K, p, t0, tf))
    subject to  x_{k+1} - F(x_k, u_k, p, t_k, h_k) = 0          (continuity, k = 0..K-1)
                x_0 - xhat in [lb0, ub0]                          (initial state, see below)
                h(x_k, u_k, p, t_k) in [h_lb, h_ub]               (path constraints at the nodes)
                b(x_0, x_K, p, t0, tf) in [b_lb, b_ub]            (boundary constraints)
                simple bounds on x_k (all nodes), u_k, and x_0 / x_K.

**Built once, re-solved from anywhere.** The initial time ``t0``, the initial-state reference
``xhat`` and (when they are fixed by equal bounds) the problem parameters ``p`` are *NLP
parameters*; the bounds ``[lb0, ub0]`` of the initial-state rows are run-time inputs. The full
problem uses ``xhat = 0`` and the problem's own initial bounds; a receding-horizon re-solve
from a measured state ``x_m`` at time ``t_m`` uses ``t0 = t_m``, ``xhat = x_m``,
``lb0 = ub0 = 0`` and releases the boundary rows that constrain only the initial state (they
describe how the *original* problem starts, not the measured state). No graph is rebuilt.
The horizon end is either fixed (``horizon="fixed_end"``: the grid shrinks to ``[t0, tf]``,
as for a rendezvous window) or moves with ``t0`` (``horizon="moving"``: ``tf = t0 + T``).

**Free parameters and a free final time** (``p_lb < p_ub`` or ``tf=None``) are appended to
every node's state as constants (``p_{k+1} = p_k``, ``tf_{k+1} = tf_k``), so that the NLP
stays stage-wise.

**Stage-wise ordering** (what structure-exploiting solvers such as fatrop need): variables
``[z_0, u_0, z_1, u_1, ..., z_{K-1}, u_{K-1}, z_K]`` and constraints, per stage ``k``, the
continuity rows first, then the stage's own rows (``k = 0``: initial-state rows, initial-only
boundary rows; every ``k``: path constraints), then the terminal rows. Boundary rows coupling
``x_0`` and ``x_K`` are allowed with IPOPT and SQP only.

**Accuracy.** RK4 with ``M`` substeps has a global error ``O((h/M)^4)``; the optimum of a ZOH
problem converges to the continuous optimum only at first order in the interval length
(``O(h)`` in the cost for a smooth optimal control), which is the accuracy a ``K``-interval
ZOH can reach. The tests state both, problem by problem.

Costates are estimated from the continuity multipliers ``nu_k`` at the interval ends,
``lambda(t_{k+1}) ~ -nu_k / (cost_scale * x_scale)`` (CasADi's Lagrangian ``f + nu^T g``),
checked against the analytic costate of the LQ problem in the tests.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional, Sequence

import casadi as ca
import numpy as np

from .problem import OptimalControlProblem
from .transcription import DEFAULT_IPOPT, Guess

#: NLP solvers :class:`MultipleShooting` can build (CasADi plugins)
SOLVERS = ("ipopt", "fatrop", "sqpmethod")

#: integration schemes of the interval map (fixed-step, explicit)
SCHEMES = ("rk4",)

HORIZONS = ("fixed_end", "moving")

#: normalised interval lengths below this are snapped to zero by :meth:`MultipleShooting.receding_breaks`
ZERO_LENGTH = 1e-9

DEFAULT_FATROP = {"print_level": 0, "tol": 1e-9, "max_iter": 3000}

DEFAULT_SQP = {"max_iter": 100, "tol_pr": 1e-9, "tol_du": 1e-9, "qpsol": "osqp"}

#: IPOPT options for a primal-dual warm start (the previous solution's multipliers are passed)
WARM_START_IPOPT = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-6,
}


def rk4_interval(ocp: OptimalControlProblem, substeps: int) -> ca.Function:
    """The interval map ``F(x, u, p, t, h) -> (xf, q)`` of ``ocp`` (CasADi SX Function).

    ``substeps`` classical RK4 steps of length ``h / substeps`` from ``(t, x)`` under the
    constant control ``u``; ``q`` is the running cost integrated with the same stages (0 when
    the problem has none)."""
    fns = ocp.functions
    x, u, p = ca.SX.sym("x", ocp.n_x), ca.SX.sym("u", ocp.n_u), ca.SX.sym("p", ocp.n_p)
    t, h = ca.SX.sym("t"), ca.SX.sym("h")
    dt = h / substeps

    def rates(xi: ca.SX, ti: ca.SX) -> tuple[ca.SX, ca.SX]:
        lag = fns["L"](xi, u, p, ti) if "L" in fns else ca.SX(0)
        return fns["f"](xi, u, p, ti), lag

    xk, q = x, ca.SX(0)
    for i in range(substeps):
        ti = t + i * dt
        k1, l1 = rates(xk, ti)
        k2, l2 = rates(xk + 0.5 * dt * k1, ti + 0.5 * dt)
        k3, l3 = rates(xk + 0.5 * dt * k2, ti + 0.5 * dt)
        k4, l4 = rates(xk + dt * k3, ti + dt)
        xk = xk + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        q = q + dt / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4)
    return ca.Function("shooting_interval", [x, u, p, t, h], [xk, q], ["x", "u", "p", "t", "h"], ["xf", "q"])


def rk4_substates(ocp: OptimalControlProblem, substeps: int) -> ca.Function:
    """``(x, u, p, t, h) -> (xs, fs)``: the ``substeps + 1`` RK4 states of one interval and the
    dynamics at them (columns), for the cubic Hermite dense output of :class:`ShootingSolution`."""
    fns = ocp.functions
    x, u, p = ca.SX.sym("x", ocp.n_x), ca.SX.sym("u", ocp.n_u), ca.SX.sym("p", ocp.n_p)
    t, h = ca.SX.sym("t"), ca.SX.sym("h")
    dt = h / substeps
    f = fns["f"]
    xs, fs, xk = [x], [f(x, u, p, t)], x
    for i in range(substeps):
        ti = t + i * dt
        k1 = f(xk, u, p, ti)
        k2 = f(xk + 0.5 * dt * k1, u, p, ti + 0.5 * dt)
        k3 = f(xk + 0.5 * dt * k2, u, p, ti + 0.5 * dt)
        k4 = f(xk + dt * k3, u, p, ti + dt)
        xk = xk + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        xs.append(xk)
        fs.append(f(xk, u, p, ti + dt))
    return ca.Function("shooting_substates", [x, u, p, t, h], [ca.horzcat(*xs), ca.horzcat(*fs)])


def hermite(ts: np.ndarray, xs: np.ndarray, fs: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Piecewise cubic Hermite interpolant through ``(ts, xs)`` with slopes ``fs`` at ``t``.

    ``ts`` (m,) increasing, ``xs`` and ``fs`` (n, m); ``t`` is clipped into ``[ts[0], ts[-1]]``.
    Fourth-order accurate, like the RK4 steps it interpolates."""
    t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), ts[0], ts[-1])
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, ts.size - 2)
    dt = ts[i + 1] - ts[i]
    s = (t - ts[i]) / dt
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s**2 * (3 - 2 * s)
    h11 = s**2 * (s - 1)
    return h00 * xs[:, i] + h10 * dt * fs[:, i] + h01 * xs[:, i + 1] + h11 * dt * fs[:, i + 1]


@dataclass
class ShootingSolution:
    """Solution of a :class:`MultipleShooting` NLP, in problem (unscaled) variables.

    ``x`` (n_x, K + 1) at the grid nodes ``t_state``; ``u`` (n_u, K), the value held on each
    interval (``t_control`` are the interval starts); ``costate`` (n_x, K) at the interval
    ends ``t_state[1:]``. ``state_at`` evaluates the optimised trajectory itself (the RK4
    substep states joined by cubic Hermite pieces), ``control_at`` the zero-order hold.
    """

    breaks: np.ndarray  # (K + 1,) normalised, 0 .. 1
    t0: float
    tf: float
    x: np.ndarray
    u: np.ndarray
    p: np.ndarray
    cost: float
    success: bool
    return_status: str
    iterations: int
    setup_time: float
    solve_time: float
    costate: np.ndarray
    substeps: int = 1
    t_sub: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    x_sub: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    f_sub: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    raw: dict = field(default_factory=dict, repr=False)

    @property
    def intervals(self) -> int:
        return int(self.u.shape[1])

    def times(self, s: np.ndarray) -> np.ndarray:
        return self.t0 + np.asarray(s) * (self.tf - self.t0)

    @property
    def t_state(self) -> np.ndarray:
        return self.times(self.breaks)

    @property
    def t_control(self) -> np.ndarray:
        return self.t_state[:-1]

    def interval_times(self, k: int) -> tuple[float, float]:
        """Start and end time of interval ``k``."""
        t = self.t_state
        return float(t[k]), float(t[k + 1])

    def locate(self, t: np.ndarray) -> np.ndarray:
        """Interval index of each time (a break belongs to the interval on its right; ``tf`` to
        the last one)."""
        idx = np.searchsorted(self.t_state, np.atleast_1d(np.asarray(t, dtype=float)), side="right") - 1
        return np.clip(idx, 0, self.intervals - 1)

    def control_at(self, t: np.ndarray, interval: int | None = None) -> np.ndarray:
        """The held control at times ``t``, shape ``(n_u, len(t))`` (``interval`` forces one)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        idx = self.locate(t) if interval is None else np.full(t.size, interval)
        return self.u[:, idx]

    def state_at(self, t: np.ndarray) -> np.ndarray:
        """The optimised state trajectory at times ``t`` (shape ``(n_x, len(t))``): cubic
        Hermite through the RK4 substep states with the dynamics as slopes (the node values at
        the nodes; clipped to ``[t0, tf]``)."""
        if self.t_sub.size == 0:
            raise ValueError("this solution carries no substep states")
        return hermite(self.t_sub, self.x_sub, self.f_sub, t)

    def as_guess(self) -> Guess:
        """This solution as a guess for another grid or transcription."""
        return Guess(x=self.state_at, u=self.control_at, p=self.p.copy(), tf=self.tf)


def _stack(blocks: Sequence[np.ndarray]) -> np.ndarray:
    return np.concatenate([np.atleast_1d(np.asarray(b, dtype=float)).ravel() for b in blocks]) if blocks else np.zeros(0)


class MultipleShooting:
    """The multiple-shooting NLP of ``ocp`` on a ZOH control grid; build once, solve many times.

    ``intervals`` equal intervals, or explicit normalised ``breaks`` (0 .. 1); ``substeps``
    RK4 steps per interval; ``solver`` one of :data:`SOLVERS` with ``options`` merged into its
    defaults (IPOPT: the options of its ``ipopt`` dictionary; fatrop: of its ``fatrop``
    dictionary; sqpmethod: top-level options such as ``qpsol``); ``nlpsol_options`` are passed
    to :func:`casadi.nlpsol` itself (e.g. ``expand``, ``jit``). ``horizon``: ``"fixed_end"`` or
    ``"moving"`` (see the module docstring). ``compile``: evaluate the NLP's functions from
    generated C code cached on disk (:mod:`tetheropt.ocp.compiled`; falls back to the CasADi
    virtual machine, with a warning, when no C compiler works).
    """

    def __init__(
        self,
        ocp: OptimalControlProblem,
        intervals: int | None = None,
        breaks: Optional[Sequence[float]] = None,
        substeps: int = 4,
        scheme: str = "rk4",
        solver: str = "ipopt",
        options: Optional[dict] = None,
        nlpsol_options: Optional[dict] = None,
        horizon: str = "fixed_end",
        expand: bool = False,
        compile: bool = False,
        compile_flags: Sequence[str] = ("-O1",),
    ) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
        if horizon not in HORIZONS:
            raise ValueError(f"horizon must be one of {HORIZONS}, got {horizon!r}")
        if horizon == "moving" and ocp.free_final_time:
            raise ValueError("a moving horizon needs a fixed final time (tf is None)")
        if substeps < 1:
            raise ValueError(f"need substeps >= 1, got {substeps}")
        if breaks is None:
            if intervals is None or intervals < 1:
                raise ValueError(f"need intervals >= 1 or explicit breaks, got intervals={intervals}")
            breaks = np.linspace(0.0, 1.0, int(intervals) + 1)
        b = np.asarray(breaks, dtype=float)
        if b.size < 2 or b[0] != 0.0 or b[-1] != 1.0 or np.any(np.diff(b) <= 0):
            raise ValueError("breaks must increase strictly from 0 to 1")
        self.ocp, self.breaks, self.substeps, self.scheme = ocp, b, int(substeps), scheme
        self.solver_name, self.horizon, self.expand = solver, horizon, expand
        self.K = b.size - 1
        self.p_free = ocp.n_p > 0 and bool(np.any(ocp.bounds["p"][0] < ocp.bounds["p"][1]))
        self.n_z = ocp.n_x + (ocp.n_p if self.p_free else 0) + (1 if ocp.free_final_time else 0)
        self.interval_map = rk4_interval(ocp, self.substeps)
        self.substates = rk4_substates(ocp, self.substeps)
        start = time.perf_counter()
        self._build(options or {}, nlpsol_options or {}, compile, tuple(compile_flags))
        self.setup_time = time.perf_counter() - start

    # ------------------------------------------------------------------ layout
    @property
    def intervals(self) -> int:
        return self.K

    def _build(self, options: dict, nlpsol_options: dict, compile: bool, flags: tuple[str, ...]) -> None:
        """The NLP from whole-grid matrix operations (a graph of O(1) nodes in K: the interval
        map and the path constraints are mapped functions), in stage-wise order."""
        ocp, K, nx, nu = self.ocp, self.K, self.ocp.n_x, self.ocp.n_u
        nz, nv = self.n_z, self.n_z + nu
        fns = ocp.functions
        sx, su, sp = (ca.DM(ocp.scales[k]) for k in ("x", "u", "p"))
        n_pfix = 0 if self.p_free else ocp.n_p
        # NLP parameters: [t0, breaks (K + 1), xhat (n_x), fixed problem parameters]
        par = ca.MX.sym("par", 1 + (K + 1) + nx + n_pfix)
        t0, s = par[0], par[1 : K + 2]
        xhat, pfix = par[K + 2 : K + 2 + nx], par[K + 2 + nx :]
        # variables [z_0, u_0, ..., z_{K-1}, u_{K-1}, z_K], scaled
        w = ca.MX.sym("w", nv * K + nz)
        V = ca.reshape(w[: nv * K], nv, K)
        Z = ca.horzcat(V[:nz, :], w[nv * K :])  # (n_z, K + 1)
        X = ca.diag(sx) @ Z[:nx, :]
        Uu = ca.diag(su) @ V[nz:, :]
        if self.p_free:
            P = ca.diag(sp) @ Z[nx : nx + ocp.n_p, :]
        else:
            P = ca.repmat(pfix, 1, K + 1) if ocp.n_p else ca.MX(0, K + 1)
        if ocp.free_final_time:
            TF = Z[nz - 1, :]
        elif self.horizon == "moving":
            TF = ca.repmat(t0 + (ocp.tf - ocp.t0), 1, K + 1)
        else:
            TF = ca.MX(ca.DM.ones(1, K + 1) * ocp.tf)
        T = t0 + s[:-1].T * (TF[:, :K] - t0)
        H = (s[1:] - s[:-1]).T * (TF[:, :K] - t0)
        xf, q = self.interval_map.map(K)(X[:, :K], Uu, P[:, :K], T, H)
        gaps = [Z[:nx, 1:] - ca.diag(1.0 / sx) @ xf]
        if self.p_free:
            gaps.append(Z[nx : nx + ocp.n_p, 1:] - Z[nx : nx + ocp.n_p, :K])
        if ocp.free_final_time:
            gaps.append(Z[nz - 1, 1:] - Z[nz - 1, :K])
        stage = [ca.vertcat(*gaps)]  # (n_z [+ n_h], K): one column per stage
        n_h = 0
        if "h" in fns:
            hk = fns["h"].map(K)(X[:, :K], Uu, P[:, :K], T)
            n_h = hk.shape[0]
            stage.append(hk)
        S = ca.vertcat(*stage)
        # boundary rows: which constrain only the initial state, only the final state, or both
        b_rows = self._boundary_rows() if "b" in fns else {"initial": [], "final": [], "mixed": []}
        if self.solver_name == "fatrop" and b_rows["mixed"]:
            raise ValueError("fatrop needs stage-wise constraints: boundary rows couple x(t0) and x(tf)")
        x0u, xKu = X[:, 0], X[:, K]
        blo, bhi = ocp.bounds["b"] if "b" in fns else (np.zeros(0), np.zeros(0))
        hlo, hhi = ocp.bounds["h"] if "h" in fns else (np.zeros(0), np.zeros(0))
        g, lbg, ubg, kinds, stages = [], [], [], [], []

        def add(expr, lo, hi, kind, stage_of_row) -> None:
            n = int(expr.shape[0])
            g.append(expr)
            lbg.append(np.broadcast_to(np.asarray(lo, dtype=float), (n,)))
            ubg.append(np.broadcast_to(np.asarray(hi, dtype=float), (n,)))
            kinds.extend(kind if isinstance(kind, list) else [kind] * n)
            stages.extend(stage_of_row if isinstance(stage_of_row, list) else [stage_of_row] * n)

        # stage 0: continuity, initial-state rows, initial boundary rows, path
        add(S[:nz, 0], 0.0, 0.0, "gap", 0)
        add(Z[:nx, 0] - ca.diag(1.0 / sx) @ xhat, -np.inf, np.inf, "x0", 0)
        if b_rows["initial"]:
            idx = b_rows["initial"]
            add(fns["b"](x0u, xKu, P[:, 0], t0, TF[:, 0])[idx], blo[idx], bhi[idx], "b_initial", 0)
        if n_h:
            add(S[nz:, 0], hlo, hhi, "path", 0)
        # stages 1 .. K-1: vec of the stage columns is stage-wise already
        if K > 1:
            per = ["gap"] * nz + ["path"] * n_h
            lo_col = np.concatenate((np.zeros(nz), hlo))
            hi_col = np.concatenate((np.zeros(nz), hhi))
            add(ca.vec(S[:, 1:]), np.tile(lo_col, K - 1), np.tile(hi_col, K - 1), per * (K - 1),
                [k for k in range(1, K) for _ in range(nz + n_h)])
        # stage K: terminal path constraint (when it does not depend on u), terminal boundary rows
        if n_h and not self._path_depends_on_u():
            add(fns["h"](xKu, ca.MX.zeros(nu), P[:, K], TF[:, K]), hlo, hhi, "path", K)
        for key in ("final", "mixed"):
            if b_rows[key]:
                idx = b_rows[key]
                add(fns["b"](x0u, xKu, P[:, K], t0, TF[:, K])[idx], blo[idx], bhi[idx], f"b_{key}", K)
        cost = ca.sum2(q)
        if "E" in fns:
            cost = cost + fns["E"](x0u, xKu, P[:, K], t0, TF[:, K])
        self._w, self._par = w, par
        self._g = ca.vertcat(*g)
        self._f = ocp.cost_scale * cost
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        self._kinds = np.asarray(kinds)
        self._stages = np.asarray(stages)
        self._equality = [bool(k in ("gap", "x0")) or bool(lo == hi) for k, lo, hi in zip(kinds, self._lbg, self._ubg)]
        self._lbw, self._ubw = self._variable_bounds()
        self.n_variables = int(w.numel())
        self.n_constraints = int(self._g.numel())
        self.n_parameters = int(par.numel())
        nlp = {"x": w, "p": par, "f": self._f, "g": self._g}
        opts = self._solver_options(options, nlpsol_options)
        if compile:
            from .compiled import compiled_nlpsol

            self.solver, self.compile_info = compiled_nlpsol("shooting", self.solver_name, nlp, opts, flags)
        else:
            self.solver, self.compile_info = ca.nlpsol("shooting", self.solver_name, nlp, opts), None

    def _path_depends_on_u(self) -> bool:
        ocp = self.ocp
        x, u, p, t = ca.SX.sym("x", ocp.n_x), ca.SX.sym("u", ocp.n_u), ca.SX.sym("p", ocp.n_p), ca.SX.sym("t")
        return bool(ca.depends_on(ocp.functions["h"](x, u, p, t), u))

    def _boundary_rows(self) -> dict[str, list[int]]:
        """Rows of ``b`` by what they constrain: ``initial`` (x(t0), not x(tf)), ``final`` (x(tf)
        or neither state), ``mixed`` (both)."""
        ocp = self.ocp
        x0, xf = ca.SX.sym("x0", ocp.n_x), ca.SX.sym("xf", ocp.n_x)
        p, t0, tf = ca.SX.sym("p", ocp.n_p), ca.SX.sym("t0"), ca.SX.sym("tf")
        expr = ocp.functions["b"](x0, xf, p, t0, tf)
        out: dict[str, list[int]] = {"initial": [], "final": [], "mixed": []}
        for i in range(expr.shape[0]):
            on0, onf = ca.depends_on(expr[i], x0), ca.depends_on(expr[i], xf)
            out["mixed" if on0 and onf else "initial" if on0 else "final"].append(i)
        return out

    def _solver_options(self, options: dict, nlpsol_options: dict) -> dict:
        base = {"print_time": False, "expand": self.expand}
        if self.solver_name == "ipopt":
            base["ipopt"] = {**DEFAULT_IPOPT, **options}
        elif self.solver_name == "fatrop":
            base.update({"structure_detection": "auto", "equality": list(self._equality)})
            base["fatrop"] = {**DEFAULT_FATROP, **options}
        else:
            sqp = {**DEFAULT_SQP, **options}
            base.update({"print_header": False, "print_iteration": False, "print_status": False})
            qp_opts = dict(sqp.pop("qpsol_options", {}))
            if sqp.get("qpsol") == "osqp":
                qp_opts.setdefault("osqp", {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 20000,
                                            "polish": True})
                qp_opts.setdefault("error_on_fail", False)
            elif sqp.get("qpsol") == "qrqp":
                qp_opts.setdefault("print_iter", False)
                qp_opts.setdefault("print_header", False)
                qp_opts.setdefault("error_on_fail", False)
            elif sqp.get("qpsol") == "hpipm":
                qp_opts.update(self.hpipm_structure())
                qp_opts.setdefault("hpipm", {"mode": "robust", "iter_max": 100, "warm_start": True})
                qp_opts.setdefault("error_on_fail", False)
            base.update(sqp)
            base["qpsol_options"] = qp_opts
        base.update(nlpsol_options)
        return base

    def hpipm_structure(self) -> dict:
        """Block sizes ``N, nx, nu, ng`` of the stage-wise NLP (CasADi's hpipm / fatrop 'manual')."""
        K = self.K
        other = self._kinds != "gap"
        ng = [int(np.count_nonzero(other & (self._stages == k))) for k in range(K + 1)]
        return {"N": K, "nx": [self.n_z] * (K + 1), "nu": [self.ocp.n_u] * K + [0], "ng": ng}

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        ocp, K = self.ocp, self.K
        sx, su, sp = (ocp.scales[k] for k in ("x", "u", "p"))
        xl, xu = ocp.bounds["x"][0] / sx, ocp.bounds["x"][1] / sx
        ul, uu = ocp.bounds["u"][0] / su, ocp.bounds["u"][1] / su

        def z_bounds(k: int) -> tuple[list, list]:
            lo, hi = [xl.copy()], [xu.copy()]
            if k == K:
                lo[0] = np.maximum(lo[0], ocp.bounds["xf"][0] / sx)
                hi[0] = np.minimum(hi[0], ocp.bounds["xf"][1] / sx)
            if self.p_free:
                lo.append(ocp.bounds["p"][0] / sp)
                hi.append(ocp.bounds["p"][1] / sp)
            if ocp.free_final_time:
                lo.append([ocp.tf_bounds[0]])
                hi.append([ocp.tf_bounds[1]])
            return lo, hi

        lo, hi = [], []
        for k in range(K + 1):
            zl, zu = z_bounds(k)
            lo += zl
            hi += zu
            if k < K:
                lo.append(ul)
                hi.append(uu)
        return _stack(lo), _stack(hi)

    # ------------------------------------------------------------------ indices
    def _offsets(self) -> tuple[np.ndarray, np.ndarray]:
        """Start index in ``w`` of each stage vector ``z_k`` and of each control ``u_k``."""
        step = self.n_z + self.ocp.n_u
        z_off = np.arange(self.K + 1) * step
        return z_off, z_off[:-1] + self.n_z

    def _unpack(self, w: np.ndarray, t0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        ocp = self.ocp
        nx, nu = ocp.n_x, ocp.n_u
        z_off, u_off = self._offsets()
        Z = np.stack([w[o : o + self.n_z] for o in z_off], axis=1)
        x = Z[:nx] * ocp.scales["x"][:, None]
        u = np.stack([w[o : o + nu] for o in u_off], axis=1) * ocp.scales["u"][:, None]
        if self.p_free:
            p = Z[nx : nx + ocp.n_p, 0] * ocp.scales["p"]
        else:
            p = ocp.bounds["p"][0].copy()
        if ocp.free_final_time:
            tf = float(Z[-1, 0])
        elif self.horizon == "moving":
            tf = float(t0 + (ocp.tf - ocp.t0))
        else:
            tf = float(ocp.tf)
        return x, u, p, tf

    def horizon_end(self, t0: float, tf_guess: float | None = None) -> float:
        ocp = self.ocp
        if ocp.free_final_time:
            return float(tf_guess if tf_guess is not None else ocp.tf_bounds[1])
        return float(t0 + (ocp.tf - ocp.t0)) if self.horizon == "moving" else float(ocp.tf)

    def pack(self, guess: Guess, t0: float | None = None, breaks: Optional[Sequence[float]] = None) -> np.ndarray:
        """Scaled NLP variables from ``guess`` on the grid ``breaks`` starting at ``t0``
        (defaults: the problem's): states at the nodes, controls at the interval midpoints
        (clipped into the bounds)."""
        ocp = self.ocp
        t0 = ocp.t0 if t0 is None else float(t0)
        tf = self.horizon_end(t0, guess.tf)
        ts = t0 + self.check_breaks(breaks) * (tf - t0)
        tm = 0.5 * (ts[1:] + ts[:-1])
        x = np.asarray(guess.x(ts), dtype=float).reshape(ocp.n_x, -1) / ocp.scales["x"][:, None]
        u = np.asarray(guess.u(tm), dtype=float).reshape(ocp.n_u, -1) / ocp.scales["u"][:, None]
        p = ocp.bounds["p"][0] if guess.p is None else np.asarray(guess.p, dtype=float)
        blocks = []
        for k in range(self.K + 1):
            blocks.append(x[:, k])
            if self.p_free:
                blocks.append(p / ocp.scales["p"])
            if ocp.free_final_time:
                blocks.append([tf])
            if k < self.K:
                blocks.append(u[:, k])
        w0 = _stack(blocks)
        if not np.all(np.isfinite(w0)):
            raise ValueError("initial guess contains non-finite values")
        return np.clip(w0, self._lbw, self._ubw)

    # ------------------------------------------------------------------ solve
    def check_breaks(self, breaks: Optional[Sequence[float]]) -> np.ndarray:
        """``breaks`` (default the constructor's) validated: K + 1 non-decreasing values from 0
        to 1; zero-length intervals are allowed (see :meth:`receding_breaks`)."""
        if breaks is None:
            return self.breaks.copy()
        b = np.asarray(breaks, dtype=float).ravel()
        if b.shape != (self.K + 1,) or b[0] != 0.0 or b[-1] != 1.0 or np.any(np.diff(b) < 0):
            raise ValueError(f"breaks must be {self.K + 1} non-decreasing values from 0 to 1")
        return b

    def receding_breaks(self, t0: float) -> np.ndarray:
        """Normalised breaks that keep the original control grid fixed in absolute time for a
        re-solve from ``t0`` (fixed-end horizon): the intervals already past have zero length,
        the one containing ``t0`` is shortened, the rest are unchanged, so a previous solution
        is a warm start interval by interval."""
        ocp = self.ocp
        if self.horizon != "fixed_end" or ocp.free_final_time:
            raise ValueError("receding breaks need a fixed horizon end")
        tf = float(ocp.tf)
        if not ocp.t0 <= t0 < tf:
            raise ValueError(f"t0 = {t0} is outside [{ocp.t0}, {tf})")
        absolute = ocp.t0 + self.breaks * (tf - ocp.t0)
        b = np.clip((absolute - t0) / (tf - t0), 0.0, 1.0)
        b[b < ZERO_LENGTH] = 0.0
        b[-1] = 1.0
        return b

    def arguments(
        self,
        t0: float | None = None,
        x0: Optional[np.ndarray] = None,
        p: Optional[np.ndarray] = None,
        breaks: Optional[Sequence[float]] = None,
    ) -> dict:
        """Run-time inputs of the solver (``p``, ``lbx``, ``ubx``, ``lbg``, ``ubg``) for a solve
        from time ``t0`` on ``breaks`` and, if given, from the fixed initial state ``x0`` (else
        the problem's own initial conditions). ``p``: values of the parameters fixed by equal
        bounds (default theirs)."""
        ocp = self.ocp
        t0 = ocp.t0 if t0 is None else float(t0)
        if not ocp.free_final_time and t0 >= self.horizon_end(t0):
            raise ValueError(f"t0 = {t0} is not before the horizon end {self.horizon_end(t0)}")
        sx = ocp.scales["x"]
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        rows0 = self._kinds == "x0"
        binit = self._kinds == "b_initial"
        if x0 is None:
            xhat = np.zeros(ocp.n_x)
            lo = np.maximum(ocp.bounds["x0"][0], ocp.bounds["x"][0]) / sx
            hi = np.minimum(ocp.bounds["x0"][1], ocp.bounds["x"][1]) / sx
            lbg[rows0], ubg[rows0] = lo, hi
        else:
            xhat = np.asarray(x0, dtype=float).ravel()
            if xhat.shape != (ocp.n_x,) or not np.all(np.isfinite(xhat)):
                raise ValueError(f"x0 must be {ocp.n_x} finite values")
            lbg[rows0], ubg[rows0] = 0.0, 0.0
            lbg[binit], ubg[binit] = -np.inf, np.inf  # the original start's conditions do not apply
        pars = [np.array([t0]), self.check_breaks(breaks), xhat]
        if not self.p_free and ocp.n_p:
            pars.append(ocp.bounds["p"][0] if p is None else np.asarray(p, dtype=float).ravel())
        lbw, ubw = self._lbw.copy(), self._ubw.copy()
        if x0 is not None:  # the measured state may lie outside the state bounds of the plan
            n = ocp.n_x
            lbw[:n] = np.minimum(lbw[:n], xhat / sx)
            ubw[:n] = np.maximum(ubw[:n], xhat / sx)
        return {"p": _stack(pars), "lbx": lbw, "ubx": ubw, "lbg": lbg, "ubg": ubg}

    def solve(
        self,
        guess: Optional[Guess] = None,
        t0: float | None = None,
        x0: Optional[np.ndarray] = None,
        warm: Optional[ShootingSolution] = None,
        p: Optional[np.ndarray] = None,
        breaks: Optional[Sequence[float]] = None,
    ) -> ShootingSolution:
        """Solve from ``guess`` (or from the previous solution ``warm``, primal and dual).

        ``t0``: start of the horizon (default the problem's ``t0``); ``x0``: fixed initial
        state (a re-solve from a measured state), default the problem's initial conditions;
        ``breaks``: the normalised grid (default the constructor's; see
        :meth:`receding_breaks`). ``warm``: a solution of *this* transcription (any ``t0`` and
        grid): its trajectory is sampled on the new grid and its multipliers are reused index by
        index. Never raises on solver failure (see ``success``)."""
        if guess is None and warm is None:
            raise ValueError("need a guess or a warm start")
        t0 = self.ocp.t0 if t0 is None else float(t0)
        b = self.check_breaks(breaks)
        args = self.arguments(t0, x0, p, b)
        if warm is not None:
            w0 = self.pack(warm.as_guess(), t0, b)
            args["lam_x0"], args["lam_g0"] = self.shifted_multipliers(warm, t0, b, fixed=x0 is not None)
        else:
            w0 = self.pack(guess, t0, b)
        if x0 is not None:  # every node at t0 (zero-length intervals) starts at the measured state
            z_off, _ = self._offsets()
            xs = np.asarray(x0, dtype=float).ravel() / self.ocp.scales["x"]
            for k in np.flatnonzero(b == 0.0):
                w0[z_off[k] : z_off[k] + self.ocp.n_x] = xs
        args["x0"] = w0
        start = time.perf_counter()
        sol = self.solver(**args)
        solve_time = time.perf_counter() - start
        return self._solution(sol, t0, b, solve_time)

    def shifted_multipliers(
        self, prev: ShootingSolution, t0: float, breaks: np.ndarray, fixed: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """Multipliers of ``prev`` (a solution of this NLP) for a solve from ``t0`` on ``breaks``.

        Index by index (the same interval on a grid fixed in absolute time, or the same
        position on a shrunk grid), except: intervals of zero length have no effect, so their
        control and state-bound multipliers are zero and their continuity multipliers are the
        costate at ``t0``; with a fixed initial state (``fixed``) the initial-state rows carry
        that costate too (their multiplier is the continuity multiplier of an interval ending at
        ``t0``), and the released initial boundary rows carry none."""
        lam_x = prev.raw["lam_x"].copy()
        lam_g = prev.raw["lam_g"].copy()
        gap = np.flatnonzero(self._kinds == "gap").reshape(self.K, self.n_z)
        nu = lam_g[gap]  # (K, n_z): row k multiplies x_{k+1} - F_k
        t_prev = prev.t_state
        # continuity multiplier at t0: interpolated between the interval ends around t0
        ends = t_prev[1:]
        nu_t0 = np.array([np.interp(t0, ends, nu[:, i]) for i in range(self.n_z)])
        zero = np.flatnonzero(np.diff(breaks) == 0.0)
        z_off, u_off = self._offsets()
        for k in zero:
            lam_x[u_off[k] : u_off[k] + self.ocp.n_u] = 0.0
            lam_x[z_off[k + 1] : z_off[k + 1] + self.n_z] = 0.0
            lam_g[gap[k]] = nu_t0
            lam_g[(self._stages == k) & (self._kinds == "path")] = 0.0
        if fixed:
            lam_g[self._kinds == "x0"] = nu_t0[: self.ocp.n_x]
            lam_g[self._kinds == "b_initial"] = 0.0
            lam_x[z_off[0] : z_off[0] + self.n_z] = 0.0
        return lam_x, lam_g

    def _solution(self, sol: dict, t0: float, breaks: np.ndarray, solve_time: float) -> ShootingSolution:
        ocp = self.ocp
        try:
            stats = self.solver.stats()
        except RuntimeError as err:  # seen with sqpmethod + hpipm after a failed QP (CasADi 3.8.2)
            stats = {"success": False, "return_status": f"stats unavailable: {str(err).splitlines()[-1]}"}
        w = np.asarray(sol["x"]).ravel()
        lam_g = np.asarray(sol["lam_g"]).ravel()
        x, u, p, tf = self._unpack(w, t0)
        ts = t0 + breaks * (tf - t0)
        h = np.diff(ts)
        pk = np.tile(np.asarray(p, dtype=float)[:, None], (1, self.K))
        xs, fs = self.substates.map(self.K)(x[:, :-1], u, pk, ts[None, :-1], h[None, :])
        xs, fs = np.asarray(xs), np.asarray(fs)
        M = self.substeps
        t_sub = (ts[:-1, None] + np.arange(M + 1)[None, :] * (h / M)[:, None])
        keep = np.ones((self.K, M + 1), dtype=bool)
        keep[1:, 0] = False  # interval starts after the first: use the previous interval's end
        order = keep.ravel()
        x_sub = xs.reshape(ocp.n_x, self.K, M + 1)
        f_sub = fs.reshape(ocp.n_x, self.K, M + 1)
        nu_gap = lam_g[self._kinds == "gap"].reshape(self.K, self.n_z).T[: ocp.n_x]
        costate = -nu_gap / (ocp.cost_scale * ocp.scales["x"][:, None])
        t_all = t_sub.ravel()[order]
        x_all = x_sub.reshape(ocp.n_x, -1)[:, order]
        f_all = f_sub.reshape(ocp.n_x, -1)[:, order]
        distinct = np.append(np.diff(t_all) > 0, True)  # zero-length intervals: keep one point
        success = bool(stats.get("success", False))
        status = str(stats.get("return_status", "unknown"))
        iters = stats.get("iter_count", -1)
        return ShootingSolution(
            breaks=breaks.copy(),
            t0=float(t0),
            tf=tf,
            x=x,
            u=u,
            p=np.asarray(p, dtype=float),
            cost=float(sol["f"]) / ocp.cost_scale,
            success=success,
            return_status=status,
            iterations=int(iters),
            setup_time=self.setup_time,
            solve_time=solve_time,
            costate=costate,
            substeps=M,
            t_sub=t_all[distinct],
            x_sub=x_all[:, distinct],
            f_sub=f_all[:, distinct],
            raw={"w": w, "lam_g": lam_g, "lam_x": np.asarray(sol["lam_x"]).ravel(), "g": np.asarray(sol["g"]).ravel()},
        )
