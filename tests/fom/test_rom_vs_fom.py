"""The reduced-order model against the full-order model it was built from (the paper's Figs. 10-11 check).

The ROM superposes the FOM's *step* responses (shipped database, kriging + exponential fits); the FOM here
time-marches a *harmonic* pitch oscillation directly. Agreement of the two is the ROM's validation. Tolerances:
the complex first harmonics must agree within 2 % of |C_L| and 5 % of |C_m|. The ROM's largest error source is
its exponential fit of the database (measured relative fit errors: 0.4-0.7 % for the lift pairs, 2.8 % for the
alpha-step pitching moment, whose acoustic spike and tail-wake dip are hardest to fit); the margins above those
leave room for the FOM's own time discretisation, which differs between step and harmonic runs.
Measured (pitch about 0.35 cbar, alpha0 = 0, 1 deg): k = 0.2, M = 0.3: C_L 0.52 %, C_m 0.68 %;
M = 0.6: C_L 0.50 %, C_m 0.39 %.
"""

import math

import pytest

from sdm_env.aero.database import load_database
from sdm_env.aero.harmonic import harmonic_response
from sdm_env.fom import runs


@pytest.mark.parametrize("mach", [0.3, 0.6])
def test_rom_reproduces_time_accurate_fom_pitch_oscillation(mach):
    k, amp = 0.2, math.radians(1.0)
    fom = runs.harmonic("sdm", "pitch", mach, k, 0.0, amp, pivot=0.35)
    rom = harmonic_response(load_database("sdm-uvlm"), "pitch", k, mach, alpha0=0.0, amplitude=amp, pivot=0.35)
    cl_f, cm_f = complex(fom.CL_re, fom.CL_im), complex(fom.Cm_re, fom.Cm_im)
    cl_r, cm_r = rom.CL, rom.Cm
    assert abs(cl_r - cl_f) < 0.02 * abs(cl_f), (cl_r, cl_f)
    assert abs(cm_r - cm_f) < 0.05 * abs(cm_f), (cm_r, cm_f)
