"""Indicial responses against independent references.

* F-16 wing α-step, normalised by its final value, against PteraSoftware (an independent UVLM; REFERENCES §2)
  at s = 2Vt/c̄ = 1, 2, 5, 10: within the reference's ±2 %. (Both are discretised UVLMs with an explicit wake;
  docs/fom.md shows how the early values move with the time step.)
* High-aspect-ratio rectangular wing against Wagner's function (exact values, REFERENCES §1) for s ≥ 2
  semichords: within 5 % (AR 80: the finite-span offset 2π/C_Lα − 1 is 4 %, and decreases with AR).
* Compressible steps: finite start near the piston value 4/M (planar limit), initial peak falling and steady
  slope rising with Mach (Leishman 1988; Lomax), final value equal to the steady solution.
"""

import math

import numpy as np
import pytest

from sdm_env.fom import geometry as g
from sdm_env.fom import runs
from sdm_env.fom.solver import SolverError


def _at(res, s_semichords, values):
    return np.interp(s_semichords, 2.0 * res.s, values)


def test_incompressible_wing_step_keeps_a_positive_apparent_mass_impulse():
    # the shape of this step is checked against a refined PteraSoftware run in test_pterasoftware.py (the coarse
    # REFERENCES values are not converged); here: the apparent-mass impulse of an incompressible step is kept
    # separately (Tobak's area includes it) and is positive for a plunge-like translation
    r = runs.step("wing", "alpha", 0.0, 0.0)
    assert r.impulse_CL > 0


def test_high_aspect_ratio_wing_follows_wagner():
    cfg = g.rectangular(80, n_chord=8, n_span=40, span_spacing="sine")
    r = runs.step(cfg, "alpha", 0.0, 0.0, runs.FOMSettings(wake_length=10.0, s_end=6.0), check_settled=False)
    # Wagner's Φ is the 2-D lift per 2π α: normalise by 2π, not by this wing's 3-D steady slope (4 % lower
    # at AR 80), whose trailing-vortex downwash needs a wake many spans long to build up
    phi = r.CL / (2.0 * math.pi)
    for s, v in {2.0: 0.66929, 5.0: 0.78820, 10.0: 0.87504}.items():
        assert _at(r, s, phi) == pytest.approx(v, rel=0.05), s


def test_compressible_step_starts_at_piston_value():
    cfg = g.rectangular(12, n_chord=6, n_span=16)
    prev_peak, prev_final = math.inf, 0.0
    for mach in (0.3, 0.5, 0.7):
        # compressible circulation develops more slowly (wake lag ∝ 1/β²): run 40 chords (with the fit's
        # integral held to the doublet-lattice low-frequency derivative the slowest lag keeps 0.33 % at 30 chords,
        # M 0.7; the former free fit settled sooner only because its slow residues were not pinned by anything)
        r = runs.step(cfg, "alpha", mach, 0.0, runs.FOMSettings(s_end=40.0))
        peak = r.CL[0]
        assert peak == pytest.approx(4.0 / mach, rel=0.15)  # Leishman/Lomax: C_N(0+)/α = 4/M
        assert peak < prev_peak  # the initial peak falls with Mach ...
        assert r.CL[-1] > prev_final  # ... the steady slope rises
        assert r.CL[-1] == pytest.approx(r.steady_CL, rel=3e-3)
        assert r.impulse_CL == 0.0
        prev_peak, prev_final = peak, r.CL[-1]


def test_steady_slope_rises_like_prandtl_glauert():
    # high-AR wing: C_Lα(M)/C_Lα(0) close to 1/β (3-D slopes rise a little less)
    cfg = g.rectangular(12, n_chord=6, n_span=16)
    a0 = runs.steady(cfg, 0.0, 1e-4).CL
    a7 = runs.steady(cfg, 0.7, 1e-4).CL
    assert 1.2 < a7 / a0 < 1.0 / math.sqrt(1 - 0.49)


@pytest.mark.parametrize("inp", ["alpha", "q", "elevator"])
def test_step_final_values_equal_steady_solution(inp):
    alpha = math.radians(6.0)
    r = runs.step("sdm", inp, 0.5, alpha)
    # the UVLM's nonlinear increment settles on its steady value (the wake's far field)
    inc_cl, inc_cm = r.CL - r.CL_c, r.Cm - r.Cm_c
    lin = r._strips["linear"]
    st_cl, st_cm = lin.steady(inp)
    assert inc_cl[-1] == pytest.approx(r.steady_CL - st_cl, rel=2e-3, abs=1e-4)
    assert inc_cm[-1] == pytest.approx(r.steady_Cm - st_cm, rel=2e-3, abs=1e-4)
    # the linear (DLM) part tends to its steady value exactly; at s = 20 its slowest lag root (0.1 per
    # chord) leaves up to ≈ 0.3 % of it (C_m: of the piston start, which sets the scale of this small moment)
    cl_inf, cm_inf = lin.step(inp, [1e4])
    assert cl_inf[0] == pytest.approx(st_cl, rel=1e-9) and cm_inf[0] == pytest.approx(st_cm, rel=1e-9, abs=1e-12)
    assert r.CL_c[-1] == pytest.approx(st_cl, rel=5e-3)
    assert abs(r.Cm_c[-1] - st_cm) < 5e-3 * abs(r.Cm_c[0])
    # the steady slopes themselves, from independent steady solves
    h = 1e-3
    if inp == "alpha":
        ref = runs.steady("sdm", 0.5, alpha)
        assert r.steady_CL == pytest.approx(ref.CL / alpha, rel=1e-6)
    elif inp == "q":
        p, m = runs.steady("sdm", 0.5, alpha, qhat=h), runs.steady("sdm", 0.5, alpha, qhat=-h)
        assert r.steady_Cm == pytest.approx((p.Cm - m.Cm) / (2 * h), rel=1e-6)
    else:
        p, m = runs.steady("sdm", 0.5, alpha, delta=h), runs.steady("sdm", 0.5, alpha, delta=-h)
        assert r.steady_CL == pytest.approx((p.CL - m.CL) / (2 * h), rel=1e-6)


def test_alpha_dependence_from_vortex_lift():
    # secant lift slope grows with α (Polhamus vortex lift of strake and wing)
    lo = runs.step("sdm", "alpha", 0.3, 0.0)
    hi = runs.step("sdm", "alpha", 0.3, math.radians(10.0))
    assert hi.steady_CL > 1.05 * lo.steady_CL
    assert hi.steady_Cm > lo.steady_Cm  # the strake's vortex lift is ahead of the moment reference


def test_unsettled_run_is_an_error():
    with pytest.raises(SolverError, match="not settled"):
        runs.step("wing", "alpha", 0.5, 0.0, runs.FOMSettings(s_end=1.0))


def test_resampled_database_grid():
    r = runs.step("sdm", "alpha", 0.5, math.radians(4.0))
    s = np.arange(2001) * 0.01
    cl, cm = r.resample(s)
    assert cl.shape == cm.shape == (2001,)
    assert cl[0] == pytest.approx(r.CL[0], rel=1e-9)  # the piston start, evaluated analytically
    assert cl[-1] == pytest.approx(r.CL[-1], rel=1e-3)
    # between native points the fine grid follows the native response
    assert np.interp(r.s[10:200], s, cl) == pytest.approx(r.CL[10:200], rel=0.02, abs=0.02)


def test_sdm_pitch_damping_range_and_mach_trend():
    # REFERENCES §3: F-16 wind-tunnel C_mq −5 … −6.6; the brief's acceptance range −3 … −9 per q̂
    cmq = [runs.step("sdm", "q", m, 0.0).steady_Cm for m in (0.3, 0.5, 0.7)]
    assert all(-9.0 < c < -3.0 for c in cmq)
    assert cmq[0] > cmq[1] > cmq[2]  # more damping at higher Mach (tail lift slope rises like 1/β)


def test_time_accurate_motion_equals_duhamel_of_the_step():
    """The database path (indicial response + Duhamel superposition) and the time-accurate path of the
    same FOM agree: a smooth 0.5° ramp at M = 0.5, within 4 % of the final value (the difference is the
    discretisation of the first chord and the α²-vortex lift the linear step leaves out)."""
    mach, amp = 0.5, math.radians(0.5)
    r = runs.step("sdm", "alpha", mach, 0.0)
    hf = 0.01
    sf = np.arange(0.0, 30.0 + hf / 2, hf)
    a_cl, a_cm = r.resample(sf[:2001])
    a_cl = np.concatenate([a_cl, np.full(sf.size - 2001, a_cl[-1])])
    a_cm = np.concatenate([a_cm, np.full(sf.size - 2001, a_cm[-1])])

    def ramp(s):
        return amp * (1.0 - np.cos(np.pi * np.clip(s / 4.0, 0.0, 1.0))) / 2.0

    da = np.diff(ramp(sf), prepend=0.0)
    mid = lambda a: np.concatenate([[a[0]], 0.5 * (a[1:] + a[:-1])])  # noqa: E731
    cl = np.convolve(da, mid(a_cl))[: sf.size]
    cm = np.convolve(da, mid(a_cm))[: sf.size]
    h = runs.FOMSettings().ds  # the same discretisation as the step (time step paired with the panels)
    s = np.arange(0.0, 30.0 + h / 2, h)
    mo = runs.motion("sdm", mach, s, ramp(s))
    assert np.max(np.abs(mo.CL - np.interp(s, sf, cl))) < 0.04 * abs(cl[-1])
    assert np.max(np.abs(mo.Cm - np.interp(s, sf, cm))) < 0.04 * np.max(np.abs(cm))
