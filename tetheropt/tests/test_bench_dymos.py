"""The Dymos models of the benchmarks (skipped unless the optional ``bench`` extra is installed)."""

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dymos")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import dymos_tether as D  # noqa: E402

from tetheropt.ocp.examples import cycloid_time  # noqa: E402
from tetheropt.tether.rendezvous import build_problem  # noqa: E402
from tetheropt.tether.scenario import load_scenario  # noqa: E402


def test_dymos_tether_ode_is_tetheropts_model_with_exact_partials():
    problem = build_problem(load_scenario(None))
    nn = 4
    p = D.om.Problem(reports=False)
    p.model.add_subsystem("ode", D.TetherODE(num_nodes=nn, problem=problem), promotes=["*"])
    p.setup()
    rng = np.random.default_rng(1)
    x = np.vstack([rng.uniform(-0.3, 0.3, (2, nn)), rng.uniform(1.0, 3.0, (2, nn)), rng.uniform(-0.1, 0.1, (4, nn))])
    u = rng.uniform(1.0, 20.0, (2, nn))
    t = np.linspace(-0.5, 0.5, nn)
    for k, name in enumerate(D.STATE_NAMES):
        p.set_val(name, x[k])
    for k, name in enumerate(D.CONTROL_NAMES):
        p.set_val(name, u[k])
    p.set_val("nu", t)
    p.run_model()
    f, lag = problem.ocp.functions["f"], problem.ocp.functions["L"]
    for i in range(nn):
        want = np.asarray(f(x[:, i], u[:, i], problem.q, t[i])).ravel()
        got = np.array([p.get_val(f"{s}_dot")[i] for s in D.STATE_NAMES])
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
        assert p.get_val("J_dot")[i] == pytest.approx(float(lag(x[:, i], u[:, i], problem.q, t[i])), rel=1e-12)
    # CasADi functions take no complex input, so the check is by central differences
    data = p.check_partials(out_stream=None, method="fd", form="central", step=1e-6)
    for comp in data.values():
        for key, d in comp.items():
            err, mag = d["abs error"], d["magnitude"]
            e = err.forward if hasattr(err, "forward") else err[0]
            m = mag.forward if hasattr(mag, "forward") else mag[0]
            assert e < 1e-6 * (1.0 + m), key


def test_dymos_brachistochrone_reaches_the_cycloid():
    p, _ = D.timed_setup(D.build_brachistochrone, 10, 3)
    r = D.run(p, D.brachistochrone_time)
    assert r["success"]
    assert r["cost"] == pytest.approx(cycloid_time(10.0, 5.0), rel=1e-4)
