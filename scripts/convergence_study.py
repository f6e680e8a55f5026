#!/usr/bin/env python
"""Grid and time-step convergence study of the FOM with Richardson extrapolation (the tables in docs/fom.md).

Proportional refinement: n_chord × n_span = n × 2n panels on the main surface (uniform chordwise spacing) with
the time step Δs = 1/n (one wake row per chordwise panel of the mean aerodynamic chord), n = 8, 12, 16, 24.
For each configuration (``wing``, ``sdm``) and Mach number it records the α-, q- and δe-step C_L and C_m at
s = 0.5, 1, 2, 5, 10 chords and steady, and the first harmonics of a pitch oscillation about 0.35 c̄. From the
three finest grids it estimates the observed order p (h = 1/n) and the extrapolated value

    f_0 = f_3 − (f_2 − f_3) / ((h_2/h_3)^p − 1),

with p clipped to [0.5, 2]; ``default_err`` is |f(default) − f_0| / max(|f_0|, floor) (floor 0.1 for C_L,
0.05 for the wing's C_m, 0.1 for the SDM's) at the default n = 12.

    python scripts/convergence_study.py [--json] [--quick] [--config wing sdm]

This study is of the vortex lattice alone, i.e. M = 0. At M > 0 the responses at α_i = 0 are the linear
doublet-lattice part (on its own boxes, independent of the vortex-lattice panels refined here) and the
vortex-lattice increment is zero, so a study of the panels would show no change at all:
``scripts/dlm_convergence.py`` studies the doublet-lattice boxes instead, and tests/fom/test_convergence.py
(marked ``slow``) refines both together at α_i = 0 and 10°.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from scipy.optimize import brentq

from sdm_env.fom import runs

S_POINTS = (0.5, 1.0, 2.0, 5.0, 10.0)
DEFAULT_N = runs.DEFAULT_N_CHORD


def responses(cfg: str, mach: float, n: int, harmonics: bool) -> dict:
    st = runs.FOMSettings(n_chord=n, n_span=2 * n, s_end=10.5)
    out: dict = {}
    inputs = ("alpha", "q", "elevator") if cfg == "sdm" else ("alpha", "q")
    for inp in inputs:
        r = runs.step(cfg, inp, mach, 0.0, st, check_settled=False)
        for name, arr, ss in (("CL", r.CL, r.steady_CL), ("Cm", r.Cm, r.steady_Cm)):
            for x in S_POINTS:
                out[f"{inp}:{name}(s={x:g})"] = float(np.interp(x, r.s, arr))
            out[f"{inp}:{name}(steady)"] = float(ss)
    if harmonics:
        for k in (0.1, 0.3):
            h = runs.harmonic(cfg, "pitch", mach, k, 0.0, math.radians(1.0), pivot=0.35, cycles=2,
                              settings=runs.FOMSettings(n_chord=n, n_span=2 * n))
            out[f"pitch k={k:g}:CL"] = complex(h.CL_re, h.CL_im)
            out[f"pitch k={k:g}:Cm"] = complex(h.Cm_re, h.Cm_im)
    runs.clear_model_cache()
    return out


def richardson(h: list[float], f: list, floor: float) -> tuple[complex, float]:
    """Extrapolated value and observed order from the three finest (h decreasing) values."""
    (h1, h2, h3), (f1, f2, f3) = h[-3:], f[-3:]
    d12, d23 = abs(f1 - f2), abs(f2 - f3)
    p = 1.0
    if d23 > 1e-6 * max(abs(f3), floor) and d12 > 0:
        def g(q):
            return (h1**q - h2**q) / (h2**q - h3**q) - d12 / d23
        try:
            p = brentq(g, 0.5, 2.0) if g(0.5) * g(2.0) < 0 else (0.5 if g(0.5) > 0 else 2.0)
        except ValueError:
            p = 1.0
    f0 = f3 - (f2 - f3) / ((h2 / h3) ** p - 1.0)
    return f0, p


def study(cfg: str, mach: float, grids: list[int], harmonics: bool) -> dict:
    t0 = time.perf_counter()
    vals = {n: responses(cfg, mach, n, harmonics) for n in grids}
    h = [1.0 / n for n in grids]
    rows = {}
    for key in vals[grids[0]]:
        f = [vals[n][key] for n in grids]
        floor = 0.1 if ":CL" in key else (0.05 if cfg == "wing" else 0.1)
        f0, p = richardson(h, f, floor)
        fd = vals[DEFAULT_N][key] if DEFAULT_N in vals else None
        err = None if fd is None else abs(fd - f0) / max(abs(f0), floor)
        enc = (lambda z: [z.real, z.imag]) if isinstance(f0, complex) else float
        rows[key] = {"values": [enc(v) for v in f], "extrapolated": enc(f0), "order": p, "default_err": err}
    return {"config": cfg, "mach": mach, "grids": [(n, 2 * n, 1.0 / n) for n in grids], "rows": rows,
            "seconds": time.perf_counter() - t0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--quick", action="store_true", help="grids 6, 8, 12 and no harmonics (a smoke run)")
    ap.add_argument("--mach", type=float, nargs="+", default=[0.0],
                    help="0 only (the vortex lattice); M > 0: see scripts/dlm_convergence.py")
    ap.add_argument("--config", nargs="+", default=["wing", "sdm"], choices=("wing", "sdm"))
    ap.add_argument("--no-harmonics", action="store_true")
    args = ap.parse_args(argv)
    if any(m != 0.0 for m in args.mach):
        ap.error("--mach: this study refines the vortex lattice, which carries no linear response at M > 0 "
                 "(the doublet-lattice route does); use scripts/dlm_convergence.py for M > 0")
    grids = [6, 8, 12] if args.quick else [8, 12, 16, 24]
    res = [study(c, m, grids, not (args.quick or args.no_harmonics)) for c in args.config for m in args.mach]
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    for r in res:
        print(f"\n{r['config']} at M = {r['mach']}: grids (n_chord, n_span, ds) {r['grids']}  [{r['seconds']:.0f} s]")
        for key, row in r["rows"].items():
            def fmt(v):
                return f"{v[0]:.4f}{v[1]:+.4f}i" if isinstance(v, list) else f"{v:.4f}"
            vals = "  ".join(fmt(v) for v in row["values"])
            err = "" if row["default_err"] is None else f"{100 * row['default_err']:5.2f} %"
            print(f"  {key:24s} {vals}   -> {fmt(row['extrapolated'])} (p {row['order']:.2f})  default {err}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
