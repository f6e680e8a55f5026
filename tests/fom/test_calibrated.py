"""The calibrated full-order model ``sdm-f16`` (sdm_env.fom.calibrated) against independent references.

References: the F-16 tables read through sdm_env.fom.f16_tables (statics, damping), the doublet-lattice linear
model read through sdm_env.fom.dlm_response (Mach rule, transients), the closed-form Goman–Khrabrov step
solution (vortex_dynamics.VortexDynamics.step_response). Two Mach numbers only (M0 = 0.2 and 0.5): each needs
one doublet-lattice solution (≈ 5–10 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sdm_env.fom import calibrated as cal
from sdm_env.fom import dlm_response
from sdm_env.fom.f16_tables import load_f16_tables
from sdm_env.fom.geometry import configuration
from sdm_env.fom.runs import FOMSettings
from sdm_env.fom.vortex_dynamics import VortexDynamics

D = math.pi / 180.0
M1 = 0.5


@pytest.fixture(scope="module")
def tables():
    return load_f16_tables()


@pytest.fixture(scope="module")
def linear():
    st = FOMSettings()
    cfg = configuration("sdm")
    return {m: dlm_response.linear_model(cfg, m, st.dlm_n_chord, st.dlm_n_span, st.dlm_refine) for m in (cal.M0, M1)}


def _vortex(alpha):
    """Independent evaluation of Σ x0_j ΔC_j (Polhamus K_v sin α|sin α| cos α at x_cp) from the public pieces."""
    vg = cal.vortex_geometry()
    shape = np.sin(alpha) * np.abs(np.sin(alpha)) * np.cos(alpha)
    x0 = [t.x0(alpha) for t in cal.transitions()]
    cl = sum(x * k * shape for x, k in zip(x0, vg.k_v))
    cm = sum(x * k * shape * (0.35 - xc) for x, k, xc in zip(x0, vg.k_v, vg.x_cp))
    return cl, cm, x0


def test_static_equals_tables_at_m0_on_the_nodes(tables):
    a = np.radians(np.arange(-10.0, 31.0, 5.0))
    d = np.radians([-24.0, -12.0, 0.0, 12.0, 24.0])
    A, Dl = np.meshgrid(a, d)
    st = cal.static(cal.M0, A, Dl)
    cl, cd, cm = tables.wind_coefficients(A, Dl, 0.0)
    for name, ref in (("CL", cl), ("Cm", cm), ("CD", cd)):
        assert np.max(np.abs(st[name] - ref)) < 1e-12, name


def test_polhamus_constants_are_physical():
    """K_v of a cranked delta of AR 3 with a 76° strake: Polhamus (NASA TN D-3767, Fig. 6) gives K_v ≈ 3.0–3.3
    for sharp deltas of AR 1–3; the sum of the two structures must lie in 2.5–4 (the FOM's own suction, not a
    fit). The strake vortex acts ahead of the wing vortex."""
    vg = cal.vortex_geometry()
    assert 2.5 < sum(vg.k_v) < 4.0
    assert all(k > 0 for k in vg.k_v)
    assert vg.x_cp[1] < vg.x_cp[0]


def test_mach_rule_is_the_dlm_slope_ratio(linear):
    rule = cal.mach_rule(M1)
    ratio = linear[M1].steady("alpha")[0] / linear[cal.M0].steady("alpha")[0]
    assert rule.r == pytest.approx(ratio, rel=1e-12)
    xac = [0.35 - linear[m].steady("alpha")[1] / linear[m].steady("alpha")[0] for m in (cal.M0, M1)]
    assert (rule.x_ac0, rule.x_ac) == pytest.approx(tuple(xac), rel=1e-12)
    # the attached static part at M is r times the tables' attached part (vortex increments not scaled)
    a = np.radians(np.linspace(-10, 30, 41))
    vcl, vcm, _ = _vortex(a)
    tcl, _, tcm = load_f16_tables().wind_coefficients(a, 0.0, 0.0)
    st = cal.static(M1, a)
    assert np.max(np.abs((st["CL"] - vcl) - ratio * (tcl - vcl))) < 1e-12
    shift = (tcl - vcl) * (xac[0] - xac[1])
    assert np.max(np.abs((st["Cm"] - vcm) - ratio * (tcm - vcm + shift))) < 1e-12
    # plausibility against an independent estimate: the Helmbold–Diederich (DATCOM) lift slope
    # 2πA / (2 + sqrt(A²β²(1 + tan²Λ_c/2 / β²) + 4)) of the reference wing (A = 3, tan Λ_c/2 = tan 40°/2)
    # rises by 4.7 % from M 0.2 to 0.5; a low-aspect-ratio wing gains far less than 1/β (13 %)
    def datcom(m):
        b2 = 1 - m * m
        return 2 * math.pi * 3 / (2 + math.sqrt(9 * b2 * (1 + (math.tan(40 * D) / 2) ** 2 / b2) + 4))

    assert ratio == pytest.approx(datcom(M1) / datcom(cal.M0), abs=0.02)


@pytest.mark.parametrize("mach", [cal.M0, M1])
def test_every_step_settles_on_the_static_value(mach, tables):
    """Long after every lag (slowest: τ1 = 9 and the DLM's b = 0.1 per chord; e^{-40} at s = 400) each step equals
    its steady value to 1e-9, and those steady values are the model's statics (independent differences)."""
    s = np.array([0.0, 1.0, 400.0])
    for a_deg in (-10.0, -5.0, 0.0, 4.0, 8.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 30.0):
        a = a_deg * D
        for inp in cal.STEP_INPUTS:
            r = cal.step(inp, mach, a, s)
            assert abs(r.CL[-1] - r.steady_CL) < 1e-9 * max(1.0, abs(r.steady_CL)), (inp, a_deg)
            assert abs(r.Cm[-1] - r.steady_Cm) < 1e-9 * max(1.0, abs(r.steady_Cm)), (inp, a_deg)
        if mach == cal.M0 and a_deg != 0.0:  # the secant's steady value is the tables' secant
            cl, _, cm = tables.wind_coefficients(np.array([0.0, a]), 0.0, 0.0)
            r = cal.step("alpha", mach, a, s)
            assert r.steady_CL == pytest.approx((cl[1] - cl[0]) / a, abs=1e-12)
            assert r.steady_Cm == pytest.approx((cm[1] - cm[0]) / a, abs=1e-12)
        if mach == cal.M0:  # the elevator step settles on the tables' elevator slope (linear in δe per cell)
            h = 6.0 * D
            cl, _, cm = tables.wind_coefficients(np.array([a, a]), np.array([h, -h]), 0.0)
            r = cal.step("elevator", mach, a, s)
            assert r.steady_CL == pytest.approx((cl[0] - cl[1]) / (2 * h), abs=1e-9)
            assert r.steady_Cm == pytest.approx((cm[0] - cm[1]) / (2 * h), abs=1e-9)


def test_alpha_step_vortex_part_is_the_exact_gk_solution(linear):
    """α-step 0 → α_i: C(s) = static(α_i) + attached deficiency + Σ ΔC_j (x_j(s) − x0_j(α_i)), with x_j the
    closed-form GK step solution; the deficiency rebuilt from the DLM linear model's own step response."""
    s = np.linspace(0.0, 60.0, 601)
    vd = VortexDynamics(cal.transitions())
    rule = cal.mach_rule(M1)
    lin = linear[M1]
    vg = cal.vortex_geometry()
    for a_deg in (16.0, 20.0, 24.0):
        a = a_deg * D
        r = cal.step("alpha", M1, a, s)
        c0 = cal.static(M1, 0.0)
        st = cal.static(M1, a)
        x = vd.step_response(0.0, a, s)  # (2, n)
        shape = math.sin(a) ** 2 * math.cos(a)
        vcl = sum((x[j] - cal.transitions()[j].x0(a)) * vg.k_v[j] * shape for j in range(2))
        vcm = sum((x[j] - cal.transitions()[j].x0(a)) * vg.k_v[j] * shape * (0.35 - vg.x_cp[j]) for j in range(2))
        v0cl, _, _ = _vortex(np.array([0.0, a]))
        att_jump = (st["CL"] - _vortex(np.array(a))[0]) - (c0["CL"] - v0cl[0])  # ΔC_L,att, 0 → α_i
        dl = (lin.step("alpha", s)[0] - lin.steady("alpha")[0]) / rule.cla * att_jump
        dm = (lin.step("alpha", s)[1] - lin.steady("alpha")[1]) / rule.cla * att_jump
        cl = c0["CL"] + a * r.CL
        cm = c0["Cm"] + a * r.Cm
        assert np.max(np.abs(cl - (st["CL"] + dl + vcl))) < 1e-10
        assert np.max(np.abs(cm - (st["Cm"] + dm + vcm))) < 1e-10


def test_step_equals_motion_with_a_step_input():
    """motion() with α ramping 0 → α_i over one interval h = 1e-3 against step() at s − h/2. The exact
    convolutions see the ramp as the step averaged over [s − h, s]: a shift of h/2 with a second-order remainder
    h²/24 Σ|a_k| b_k² |Δu| < 1e-6 here; the states start relaxing one interval late and their forcing is
    linearised over it: ≲ (h/τ1) Σ_j |Δx0_j| ΔC_j ≈ 1.4e-5. Tolerance 1e-4 (measured 1.4e-5 in C_L, 2.4e-5 in
    C_m); a jump placed at the first output point instead of s = 0 would show as 5e-3."""
    h = 1e-3
    s = np.arange(0.0, 20.0 + h / 2, h)
    a_i = 20.0 * D
    alpha = np.where(s > 0, a_i, 0.0)
    m = cal.motion(M1, s, alpha)
    r = cal.step("alpha", M1, a_i, s[1:] - h / 2)
    c0 = cal.static(M1, 0.0)
    for name, ref0, per in (("CL", c0["CL"], r.CL), ("Cm", c0["Cm"], r.Cm)):
        err = np.max(np.abs(getattr(m, name)[1:] - (ref0 + a_i * per)))
        assert err < 1e-4, (name, err)


def test_linear_limit_is_the_dlm_response_scaled(linear, tables):
    """Small amplitude (1e-4 rad) at α0 = 3° (attached, inside one table cell): the transient C(s) − C_static(α(s))
    of an α-only motion is the linear FOM's transient at M times ∂C_L,att,T/∂α / C_Lα,lin(M0) (= r(M) ×
    ∂C_L,att,T/∂α / C_Lα,lin(M)); tolerance 1e-3 relative: the vortex-lift curvature over the amplitude
    (2 K_v A / slope ≈ 2e-4) and the states' x0' at 3° (≈ 1e-3 per rad × ΔC ≈ 0.01)."""
    a0, amp = 3.0 * D, 1e-4
    s = np.arange(0.0, 30.0, 0.01)
    alpha = a0 + amp * np.sin(0.3 * s) * (s > 0)
    lin = linear[M1]
    hs = 1e-6
    cl_t = tables.wind_coefficients(np.array([a0 - hs, a0 + hs]), 0.0, 0.0)[0] - _vortex(np.array([a0 - hs, a0 + hs]))[0]
    slope_t = (cl_t[1] - cl_t[0]) / (2 * hs)
    scale = slope_t / linear[cal.M0].steady("alpha")[0]
    m = cal.motion(M1, s, alpha)
    st = cal.static(M1, alpha)
    cl_lin, cm_lin = lin.simulate(s, alpha - a0, np.zeros_like(s))
    tl = cl_lin - lin.steady("alpha")[0] * (alpha - a0)
    tm = cm_lin - lin.steady("alpha")[1] * (alpha - a0)
    for got, ref in ((m.CL - st["CL"], scale * tl), (m.Cm - st["Cm"], scale * tm)):
        assert np.max(np.abs(got - ref)) < 1e-3 * np.max(np.abs(ref))


def test_low_frequency_pitch_damping_is_the_tables(tables):
    """Pitch about x_ref at k = 0.005, α0 = 2.5° ± 1° (attached flow, one table cell): Im(Ĉ/Â)/k → the tables'
    forced-oscillation sums (CZq, CXq rotated; CMq). Tolerance 0.5 %: the next terms of the lags in k (at the
    slowest DLM pole b = 0.1 per chord, (2k/b)² = 1e-2 of that pole's small share) and the states' x0' at 2.5°
    (measured 0.07 % in C_L, 0.01 % in C_m)."""
    k, a0, amp, n = 0.005, 2.5 * D, 1.0 * D, 400
    w = 2 * k
    s = np.arange(3 * n + 1) * (2 * math.pi / w) / n
    a = a0 + amp * np.cos(w * s)
    q = -0.5 * amp * w * np.sin(w * s)
    m = cal.motion(cal.M0, s, a, q)
    last = slice(s.size - 1 - n, s.size - 1)
    e = np.exp(-1j * w * s[last])
    cxq, czq, cmq = tables.damping(a0)
    clq = -czq * math.cos(a0) + cxq * math.sin(a0)
    assert (2 * np.mean(m.CL[last] * e) / amp).imag / k == pytest.approx(clq, rel=5e-3)
    assert (2 * np.mean(m.Cm[last] * e) / amp).imag / k == pytest.approx(cmq, rel=5e-3)


def test_hysteresis_through_breakdown():
    """α-only oscillation (q̂ = 0) of ±8° at k = 0.02, M 0.5: through breakdown (α0 = 19.5°) the loop ∮ C_L dα is
    positive (vortex lift lags: more lift on the upstroke) and at least 5× the loop of the same motion in attached
    flow (α0 = 0°, where only the attached lags act)."""
    k, amp, n = 0.02, 8.0 * D, 400
    w = 2 * k
    s = np.arange(3 * n + 1) * (2 * math.pi / w) / n
    areas = []
    for a0 in (19.5 * D, 0.0):
        a = a0 + amp * np.sin(w * s)
        m = cal.motion(M1, s, a)
        last = slice(s.size - 1 - n, s.size)
        cl, al = m.CL[last], a[last]
        areas.append(float(np.sum(0.5 * (cl[1:] + cl[:-1]) * np.diff(al))))
    assert areas[0] > 0.0
    assert areas[0] > 5.0 * abs(areas[1]), areas


def test_batched_motion_equals_single_runs():
    s = np.linspace(0.0, 10.0, 201)
    a = np.stack([10 * D + 5 * D * np.sin(0.4 * s), 20 * D + 2 * D * np.cos(0.2 * s)])
    d = np.stack([np.zeros_like(s), 2 * D * np.sin(s)])
    mb = cal.motion(cal.M0, s, a, None, d)
    for i in range(2):
        mi = cal.motion(cal.M0, s, a[i], None, d[i])
        assert np.max(np.abs(mb.CL[i] - mi.CL)) < 1e-13
        assert np.max(np.abs(mb.Cm[i] - mi.Cm)) < 1e-13


def test_pivot_moves_the_moment_reference():
    s = np.linspace(0.0, 5.0, 101)
    a = np.full_like(s, 5 * D)
    m0 = cal.motion(cal.M0, s, a)
    m1 = cal.motion(cal.M0, s, a, pivot=0.25)
    assert np.max(np.abs(m1.Cm - (m0.Cm + (0.25 - 0.35) * m0.CL))) < 1e-13


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: cal.static(0.1, 0.0), "mach"),
        (lambda: cal.static(0.8, 0.0), "mach"),
        (lambda: cal.static(cal.M0, 31 * D), "alpha"),
        (lambda: cal.static(cal.M0, -11 * D), "alpha"),
        (lambda: cal.static(cal.M0, 0.0, 25 * D), "delta"),
        (lambda: cal.motion(cal.M0, [0.0, 1.0], [0.0, np.nan]), "alpha"),
        (lambda: cal.motion(cal.M0, [0.0, 0.0, 1.0], 0.0), "s must"),
        (lambda: cal.motion(cal.M0, [0.0, 1.0], 0.0, [0.0, np.inf]), "qhat"),
        (lambda: cal.motion(cal.M0, [0.0, 1.0], 0.0, pivot=5.0), "pivot"),
        (lambda: cal.motion(cal.M0, [0.0, 1.0, 2.0], [0.0, 1.0]), "alpha"),
        (lambda: cal.step("beta", cal.M0, 0.0, [0.0, 1.0]), "inp"),
        (lambda: cal.step("alpha", cal.M0, 0.0, [-1.0, 1.0]), "s must"),
        (lambda: cal.step("q", "fast", 0.0, [0.0, 1.0]), "mach"),
    ],
)
def test_bad_input_names_the_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()
