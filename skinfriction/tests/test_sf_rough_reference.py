"""Eq. (3) with Eq. (2) against the published fully-rough flat-plate law (low speed).

Reference (a published correlation, not data): the Prandtl-Schlichting fully
rough plate, local ``c_f = (2.87 + 1.58 lg(x/k_s))^-2.5`` for ``1e2 < x/k_s <
1e6`` (H. Schlichting, *Boundary-Layer Theory*, as quoted in Jaffer,
arXiv:1810.05743, Eq. 3; the book itself was not available here).  It holds
in the fully rough regime, so the comparison is made where ``k_s+ = Re_k >=
70``; M = 0.3 adiabatic, sea level, x = 1 m, ``Re_k^c = 5`` (the default).
The disagreement measured is asserted and shown in the README.
"""

import numpy as np
import pytest

from skinfriction import skin_friction
from skinfriction.properties import FlowState

X_OVER_K = [100.0, 200.0, 500.0, 1000.0, 2000.0]
# Measured (c_f,Eq.3 / c_f,Prandtl-Schlichting - 1):
MEASURED = {100.0: -0.163, 200.0: -0.066, 500.0: 0.044, 1000.0: 0.109, 2000.0: 0.152}


def case(x_over_k):
    st = FlowState.create(0.3, 288.15, 288.15, 101325.0)
    res = skin_friction(0.3, 288.15, float(st.t_r), x=1.0, p_e=101325.0, k_s=1.0 / x_over_k)
    ref = (2.87 + 1.58 * np.log10(x_over_k)) ** -2.5
    return res, ref


@pytest.mark.parametrize("x_over_k", X_OVER_K)
def test_eq3_against_fully_rough_plate_law(x_over_k):
    res, ref = case(x_over_k)
    assert res.re_k >= 70.0  # fully rough: the reference law applies
    assert float(res.cf) / ref - 1 == pytest.approx(MEASURED[x_over_k], abs=0.002)
    assert abs(float(res.cf) / ref - 1) < 0.17


def test_most_rough_case_is_flagged_as_eq3_extrapolation():
    res, _ = case(100.0)
    assert res.re_k > 1e3 and res.flags["eq3-roughness:re_k"]
