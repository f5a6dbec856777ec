"""Smooth wall: Karman-Schoenherr laws, Van Driest II against published values, limits."""

import hashlib
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from skinfriction.properties import FlowState
from skinfriction.smooth import (
    SpaldingChi,
    VanDriestII,
    compressibility_factor,
    karman_schoenherr_average,
    karman_schoenherr_local,
    karman_schoenherr_local_re_theta,
)

RE_X = np.logspace(5, 9, 17)


def test_karman_schoenherr_average_satisfies_its_implicit_law():
    cf = karman_schoenherr_average(RE_X)
    residual = 0.242 / np.sqrt(cf) - np.log10(RE_X * cf)
    assert np.max(np.abs(residual)) < 1e-12


def test_local_law_is_derivative_of_plate_average():
    # c_f = d(Re_x C_F)/d(Re_x), checked by central differences (independent of the formula).
    h = RE_X * 1e-5
    num = ((RE_X + h) * karman_schoenherr_average(RE_X + h)
           - (RE_X - h) * karman_schoenherr_average(RE_X - h)) / (2 * h)
    assert np.allclose(karman_schoenherr_local(RE_X), num, rtol=1e-8)


def test_local_re_x_law_matches_tmr_re_theta_fit():
    # Incompressible flat plate: Re_theta = Re_x C_F / 2 (momentum integral).  The TMR
    # Re_theta fit and the exact derivative are two forms of one law: agree to 2.1e-4.
    re_theta = RE_X * karman_schoenherr_average(RE_X) / 2
    ratio = karman_schoenherr_local(RE_X) / karman_schoenherr_local_re_theta(re_theta)
    assert np.max(np.abs(ratio - 1)) < 2.5e-4


DATA = Path(__file__).resolve().parent / "data"
TMR_FILE = DATA / "cf_vandriestII.dat"
TMR_SHA256 = "06ee88290744e17c63add43d60d0b8064988edb3fa92fb4e0760495bfbec4a04"
# The file carries 10 digits but its values scatter by up to 4.8e-7 relative around the
# formula (single-precision generation, see its Fortran source on the TMR site): 1e-6.
TMR_RTOL = 1e-6


def tmr_zones():
    """Zones of the NASA TMR file: {(Mach, Tw/Tinf): array (n, 2) of (Re_theta, cf)}."""
    text = TMR_FILE.read_text()
    zones = {}
    for block in text.split("ZONE")[1:]:
        head, *rows = block.strip().splitlines()
        m = re.search(r"M=([0-9.]+), Tw/Tini=([0-9.]+)", head)
        zones[(float(m[1]), float(m[2]))] = np.loadtxt(rows)
    return zones


def test_tmr_file_is_the_published_one():
    assert hashlib.sha256(TMR_FILE.read_bytes()).hexdigest() == TMR_SHA256
    zones = tmr_zones()
    assert sorted(zones) == [(2.0, 1.712), (5.0, 1.09), (5.0, 2.725), (5.0, 5.45)]
    assert sum(len(v) for v in zones.values()) == 4 * 2481


@pytest.mark.parametrize("mach, tw_ratio", [(2.0, 1.712), (5.0, 1.09), (5.0, 2.725), (5.0, 5.45)])
def test_van_driest_ii_against_the_whole_nasa_tmr_file(mach, tw_ratio):
    # Every point of the zone: T_inf = 300 K, r = 0.89, Sutherland (file header, TMR page).
    data = tmr_zones()[(mach, tw_ratio)]
    state = FlowState.create(mach, 300.0, 300.0 * tw_ratio, recovery_factor=0.89)
    cf = VanDriestII().transformation(state).cf_local_re_theta(data[:, 0])
    rel = cf / data[:, 1] - 1.0
    assert len(data) == 2481
    assert np.max(np.abs(rel)) < TMR_RTOL


@pytest.mark.parametrize("mach, tw_ratio", [(2.0, 1.712), (5.0, 1.09), (5.0, 2.725), (5.0, 5.45)])
def test_van_driest_ii_re_x_path_consistent_with_tmr_values(mach, tw_ratio):
    # The Re_x path (used by the method) at the Re_x whose Re_theta = Re_x C_F/2 is a TMR
    # tabulated point reproduces the TMR value within the 2.5e-4 form difference above.
    data = tmr_zones()[(mach, tw_ratio)][::160]
    tr = VanDriestII().transformation(FlowState.create(mach, 300.0, 300.0 * tw_ratio))
    for re_theta, cf_ref in data:
        if re_theta < 500.0:  # Re_x below the package's turbulent range 1e5
            continue
        re_x = brentq(lambda rx: rx * tr.cf_average(rx) / 2 - re_theta, 1e3, 1e10, rtol=1e-14)
        assert tr.cf_local(re_x) == pytest.approx(cf_ref, rel=3e-4)


def test_hand_computed_van_driest_ii_case():
    # Worked independently with the textbook arcsin formula and a scalar KS solve.
    mach, t_e, t_w, r, g, re_x = 2.5, 250.0, 400.0, 0.89, 1.4, 3.0e7
    m = r * (g - 1) / 2 * mach**2
    t_aw = t_e * (1 + m)
    a = math.sqrt(m * t_e / t_w)
    b = t_aw / t_w - 1
    q = math.sqrt(b * b + 4 * a * a)
    f_c = (t_aw / t_e - 1) / (math.asin((2 * a * a - b) / q) + math.asin(b / q)) ** 2
    mu = lambda t: t**1.5 / (t + 110.4)  # noqa: E731 - Sutherland up to a constant
    f_rx = (mu(t_e) / mu(t_w)) / f_c
    cf_avg = brentq(lambda c: 0.242 / math.sqrt(c) - math.log10(re_x * f_rx * c), 1e-5, 0.1,
                    xtol=1e-18, rtol=1e-15)
    cf_local_inc = 0.242 * cf_avg / (0.242 + 0.8685889638 * math.sqrt(cf_avg))
    tr = VanDriestII().transformation(FlowState.create(mach, t_e, t_w, recovery_factor=r))
    assert tr.f_c == pytest.approx(f_c, rel=1e-13)
    assert tr.cf_average(re_x) == pytest.approx(cf_avg / f_c, rel=1e-12)
    assert tr.cf_local(re_x) == pytest.approx(cf_local_inc / f_c, rel=1e-9)


def test_compressibility_factor_equals_textbook_arcsin_form():
    for mach in (0.3, 1.0, 3.0, 6.0, 10.0):
        for tw in (100.0, 300.0, 900.0, 2000.0):
            m = 0.89 * 0.2 * mach**2
            a = math.sqrt(m * 250.0 / tw)
            b = (1 + m) * 250.0 / tw - 1
            q = math.sqrt(b * b + 4 * a * a)
            ref = m / (math.asin((2 * a * a - b) / q) + math.asin(b / q)) ** 2
            assert compressibility_factor(mach, 250.0, tw, 0.89, 1.4) == pytest.approx(ref, rel=1e-11)


@pytest.mark.parametrize("model", [VanDriestII(), SpaldingChi()])
@pytest.mark.parametrize("mach", [0.0, 1e-8, 1e-5])
def test_mach_to_zero_reduces_to_incompressible_law(model, mach):
    # Adiabatic wall (T_w = T_r -> T_e): both theories must collapse onto Karman-Schoenherr.
    state0 = FlowState.create(mach, 288.15, 288.15)
    state = FlowState.create(mach, 288.15, state0.t_r)
    tr = model.transformation(state)
    assert np.allclose(tr.cf_local(RE_X), karman_schoenherr_local(RE_X), rtol=1e-9, atol=0)
    if mach == 0.0:
        assert np.array_equal(tr.cf_local(RE_X), karman_schoenherr_local(RE_X)) or np.allclose(
            tr.cf_local(RE_X), karman_schoenherr_local(RE_X), rtol=1e-14, atol=0)
        assert np.allclose(tr.cf_average(RE_X), karman_schoenherr_average(RE_X), rtol=1e-14)


def test_low_speed_heated_wall_limit_of_f_c():
    # M = 0: 1/sqrt(F_c) = int_0^1 sqrt(T_e/T_w) du' over a linear Crocco profile
    # -> F_c = ((1 + sqrt(T_w/T_e))/2)^2, an independent closed form.
    for ratio in (0.3, 1.0, 2.0, 5.0):
        expected = ((1 + math.sqrt(ratio)) / 2) ** 2
        assert compressibility_factor(0.0, 300.0, 300.0 * ratio, 0.89, 1.4) == pytest.approx(expected, rel=1e-14)
        assert compressibility_factor(1e-7, 300.0, 300.0 * ratio, 0.89, 1.4) == pytest.approx(expected, rel=1e-10)


def test_spalding_chi_f_re_theta_forms_agree():
    # (T_r/T_e)^0.772 (T_w/T_e)^-1.474 == 1 / ((T_w/T_e)^0.702 (T_w/T_r)^0.772): identity.
    state = FlowState.create(np.array([1.5, 3.0, 6.0]), 220.0, np.array([200.0, 600.0, 1500.0]))
    f = SpaldingChi().transformation(state).f_re_theta
    alt = 1.0 / ((state.t_w / state.t_e) ** 0.702 * (state.t_w / state.t_r) ** 0.772)
    assert np.allclose(f, alt, rtol=1e-13)


def test_spalding_chi_and_van_driest_ii_close_for_adiabatic_supersonic_plate():
    # Sanity only (Hopkins & Inouye rate both within ~10 % of data): not a validation.
    state = FlowState.create(2.0, 220.0, 1.0)
    state = FlowState.create(2.0, 220.0, state.t_r)
    vd = VanDriestII().transformation(state).cf_local(1e7)
    sc = SpaldingChi().transformation(state).cf_local(1e7)
    assert abs(sc / vd - 1) < 0.15


def test_keyes_option_changes_only_viscosity_ratio():
    s1 = FlowState.create(6.0, 60.0, 300.0, viscosity_law="sutherland")
    s2 = FlowState.create(6.0, 60.0, 300.0, viscosity_law="keyes")
    t1, t2 = VanDriestII().transformation(s1), VanDriestII().transformation(s2)
    assert t1.f_c == t2.f_c
    assert t1.f_re_theta != pytest.approx(t2.f_re_theta, rel=1e-3)
