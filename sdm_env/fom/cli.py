"""``sdm-env fom ...`` and ``sdm-env database ...`` commands (full-order model and databases).

Bad input (Mach outside (0, 1), |α| > 20°, degenerate panel counts, k outside [0.01, 2], a pivot outside
[-1, 2] c̄, a missing output folder, a cache directory that is a file) exits with status 2 and a one-line message
on stderr, before any work. ``fom step`` prints an unsettled response with ``"settled": false`` and a warning;
``--require-settled`` makes it an error (database builds always require settled steps).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from sdm_env._argtypes import float_in, int_in

__all__ = ["register"]

_HARMONIC_HELP = (
    "First harmonics of a pitch or plunge oscillation per radian of amplitude. Convention: the input is "
    "A0 + Re{AMP e^{i w t}} (AMP real, i.e. A0 + AMP cos(w t)); the outputs satisfy "
    "C ~ C_mean + Re{(C_re + i C_im) AMP e^{i w t}}, so C_re + i C_im is the complex first harmonic of C divided "
    "by AMP. k = w cbar / (2 V). Pitch: theta = alpha, rotation and moment about --pivot; Im/k is the damping "
    "sum (C_mq + C_malphadot per q cbar/2V). Plunge: AMP is the effective angle-of-attack amplitude hdot/V."
)


class _UserError(Exception):
    pass


def _mach(value: str) -> float:
    m = float(value)
    if not (0.0 < m < 1.0) or not math.isfinite(m):
        raise argparse.ArgumentTypeError(f"Mach number must satisfy 0 < M < 1, got {value}")
    return m


def _alpha_deg(value: str) -> float:
    """An angle in degrees within the widest range of any configuration (each one checks its own: |alpha| <= 20
    for wing and sdm, -10..30 for sdm-f16)."""
    a = float(value)
    from .calibrated import ALPHA_RANGE_DEG
    from .runs import ALPHA_MAX_DEG

    lo, hi = min(-ALPHA_MAX_DEG, ALPHA_RANGE_DEG[0]), max(ALPHA_MAX_DEG, ALPHA_RANGE_DEG[1])
    if not math.isfinite(a) or not lo <= a <= hi:
        raise argparse.ArgumentTypeError(f"alpha must lie in [{lo:g}, {hi:g}] deg (|alpha| <= {ALPHA_MAX_DEG:g} for wing "
                                         f"and sdm, {ALPHA_RANGE_DEG[0]:g}..{ALPHA_RANGE_DEG[1]:g} for sdm-f16), got {value}")
    return a


F16 = "sdm-f16"  # the calibrated model (sdm_env.fom.calibrated): F-16 tables + vortex states + DLM transients


def _check_f16(args) -> None:
    """Options of the vortex-lattice configurations that do not apply to sdm-f16 are errors, not ignored."""
    for opt in ("n_chord", "n_span"):
        if getattr(args, opt, None) is not None:
            raise ValueError(f"--{opt.replace('_', '-')} does not apply to --config {F16} (no panels: its linear part "
                             "is the doublet-lattice model at the FOMSettings defaults)")
    from .calibrated import ALPHA_RANGE_DEG, MACH_RANGE

    if not MACH_RANGE[0] <= args.mach <= MACH_RANGE[1]:
        raise ValueError(f"--mach must lie in [{MACH_RANGE[0]:g}, {MACH_RANGE[1]:g}] for --config {F16}, got {args.mach:g}")
    for opt in ("alpha_deg", "alpha0_deg"):
        a = getattr(args, opt, None)
        if a is not None and not ALPHA_RANGE_DEG[0] <= a <= ALPHA_RANGE_DEG[1]:
            raise ValueError(f"--{opt.replace('_', '-')} must lie in [{ALPHA_RANGE_DEG[0]:g}, {ALPHA_RANGE_DEG[1]:g}] "
                             f"for --config {F16}, got {a:g}")




def _positive_float(value: str) -> float:
    v = float(value)
    if not (v > 0) or not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {value}")
    return v


def _nonnegative_float(value: str) -> float:
    v = float(value)
    if not (v >= 0) or not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {value}")
    return v


# Limits of `fom harmonic`, checked before any work: below k = 0.01 one cycle is > 300 chords of travel (minutes
# and gigabytes of wake), above k = 2 a cycle is shorter than the wake resolution of the default time step; the
# pivot range covers the moment references and pitch axes of the validation cases (-1 to 2 cbar from the MAC LE).
K_MIN, K_MAX = 0.01, 2.0
PIVOT_MIN, PIVOT_MAX = -1.0, 2.0
CYCLES_MAX = 20


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", choices=("wing", "sdm", "sdm-f16"), default="sdm",
                   help=("configuration (default sdm): the vortex-lattice wing or SDM, or sdm-f16, the F-16-calibrated "
                         "model with vortex-breakdown states (alpha -10..30 deg, M 0.2-0.7; docs/high_alpha.md)"))
    p.add_argument("--mach", type=_mach, required=True, help="Mach number, 0 < M < 1 (validated for 0.3-0.7)")
    p.add_argument("--n-chord", type=int_in("--n-chord", 1), default=None,
                   help="chordwise panels of the main surface (default 12, uniform spacing; the tail of sdm gets half of them)")
    p.add_argument("--n-span", type=int_in("--n-span", 1), default=None,
                   help="spanwise panels of the main half surface (default 24)")
    p.add_argument("--ds", type=_positive_float, default=None,
                   help="solver time step in chords, also the wake-row length (default 1/n_chord; sdm-f16: output step, default 0.01)")
    p.add_argument("--increment-refine", type=_nonnegative_float, default=None,
                   help=("ratio of the coarser companion grid of the Richardson extrapolation of the nonlinear "
                         "increment at M > 0 (default 1.5: the increment from n_chord x n_span and from 2/3 of "
                         "those counts at 1.5 ds; 0 or 1: no extrapolation)"))
    p.add_argument("--json", action="store_true", help="print one JSON object")


def register(subparsers) -> None:
    """Add the ``fom`` and ``database`` commands to an argparse subparsers object."""
    fom = subparsers.add_parser("fom", help="full-order model (UVLM) runs",
                                description="Unsteady vortex-lattice full-order model of the SDM (docs/fom.md).")
    sub = fom.add_subparsers(dest="fom_command", metavar="SUBCOMMAND")

    p = sub.add_parser("steady", help="steady CL, Cm, CDi", description="Steady solution at (alpha, M).")
    _common(p)
    p.add_argument("--alpha-deg", type=_alpha_deg, required=True, help="angle of attack [deg], |alpha| <= 20")
    p.set_defaults(func=_steady)

    p = sub.add_parser("step", help="indicial (step) response",
                       description=("Response to a step in alpha (translation 0 -> alpha, secant per rad), q "
                                    "(unit qhat = q cbar/2V about the moment reference from the steady state at "
                                    "alpha, per unit qhat) or elevator (all-moving tail from the steady state at "
                                    "alpha, per rad), on s = V t / cbar."))
    _common(p)
    p.add_argument("--input", choices=("alpha", "q", "elevator", "alpha_local"), required=True,
                   help="alpha_local (sdm-f16 only): small alpha-step from the steady state at --alpha-deg, per rad")
    p.add_argument("--alpha-deg", type=_alpha_deg, default=0.0,
                   help="sample angle of attack [deg], >= 0 (sdm-f16: -10..30, signed)")
    p.add_argument("--s-end", type=_positive_float, default=20.0, help="run length in chords (default 20)")
    p.add_argument("--require-settled", action="store_true",
                   help=("fail (exit 2) when the response has not settled on the steady solution by --s-end "
                         "(default: print it with \"settled\": false and a warning)"))
    p.set_defaults(func=_step)

    p = sub.add_parser("harmonic", help="pitch/plunge oscillation first harmonics", description=_HARMONIC_HELP)
    _common(p)
    p.add_argument("--motion", choices=("pitch", "plunge"), required=True)
    p.add_argument("--k", type=float_in("--k", K_MIN, K_MAX), required=True,
                   help=f"reduced frequency w cbar / (2V), {K_MIN:g} <= k <= {K_MAX:g}")
    p.add_argument("--alpha0-deg", type=_alpha_deg, default=0.0, help="mean angle of attack [deg]")
    p.add_argument("--amplitude-deg", type=_positive_float, default=1.0,
                   help="amplitude [deg] (default 1); |alpha0| + amplitude <= 20")
    p.add_argument("--pivot", type=float_in("--pivot", PIVOT_MIN, PIVOT_MAX), default=0.35,
                   help=("pivot and moment reference, fraction of cbar aft of the MAC leading edge, "
                         f"{PIVOT_MIN:g} to {PIVOT_MAX:g} (default 0.35)"))
    p.add_argument("--cycles", type=int_in("--cycles", 1, CYCLES_MAX), default=3,
                   help=f"cycles run, 1 to {CYCLES_MAX}; the last is analysed (default 3)")
    p.set_defaults(func=_harmonic)
    fom.set_defaults(func=lambda args: _help(fom))

    db = subparsers.add_parser("database", help="build or inspect indicial databases",
                               description="Build an indicial database with the FOM, or describe one.")
    dsub = db.add_subparsers(dest="database_command", metavar="SUBCOMMAND")
    p = dsub.add_parser("build", help="build a database with the FOM",
                        description="Run the FOM over a design and write an indicial database (.npz); resumable.")
    p.add_argument("--design", choices=("paper", "small", "f16", "f16-coarse"), default="paper",
                   help="paper, small: vortex-lattice sdm; f16, f16-coarse: the sdm-f16 model (no cache, no workers)")
    p.add_argument("--out", required=True, help="output .npz path")
    p.add_argument("--workers", type=int_in("--workers", 1), default=None, help="worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help=("run the Mach levels on a dask.distributed cluster, e.g. tcp://host:8786 (extra "
                         "'distributed'; the workers must see --cache-dir, e.g. on a shared file system)"))
    p.add_argument("--cache-dir", default=None, help="per-sample cache (default ./.fom_cache)")
    p.add_argument("--json", action="store_true", help="print a JSON report")
    p.set_defaults(func=_db_build)
    p = dsub.add_parser("info", help="describe a database", description="Summary of a database.")
    p.add_argument("database", metavar="NAME", nargs="?", default=None, help="registered name, .npz file or CSV folder (default: the environments' database)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_db_info)
    db.set_defaults(func=lambda args: _help(db))


def _help(parser) -> int:
    parser.print_help(sys.stderr)
    return 2


def _settings(args, s_end: float | None = None):
    from .runs import FOMSettings

    kw = {}
    if args.n_chord is not None:
        kw["n_chord"] = args.n_chord
    if args.n_span is not None:
        kw["n_span"] = args.n_span
    if args.ds is not None:
        kw["ds"] = args.ds
    if s_end is not None:
        kw["s_end"] = s_end
    if getattr(args, "increment_refine", None) is not None:
        kw["increment_refine"] = args.increment_refine or None
    return FOMSettings(**kw)


def _discretisation(args, settings) -> dict:
    """Panel counts and time step actually used (``n_chord``/``n_span`` of the main surface)."""
    from .geometry import similar_companion
    from .runs import resolve_configuration

    cfg = resolve_configuration(args.config, settings)
    main = cfg.surfaces[0]
    r = settings.increment_refine
    applied = r if (r is not None and similar_companion(cfg, r) is not None) else None
    return {"n_chord": int(main.n_chord), "n_span": int(main.n_span), "ds": float(settings.ds),
            "n_panels": int(cfg.n_panels), "increment_refine": applied}


def _disc_line(d: dict) -> str:
    inc = (f"; nonlinear increment extrapolated with a companion grid of 1/{d['increment_refine']:g} the counts"
           if d.get("increment_refine") else "")
    return f"  grid: {d['n_chord']} x {d['n_span']} panels (main surface), {d['n_panels']} in all; ds = {d['ds']:g}{inc}"


def _guard(fn):
    def wrapped(args) -> int:
        from .geometry import GeometryError
        from .solver import SolverError

        try:
            return fn(args)
        except (GeometryError, SolverError, ValueError) as exc:
            print(f"sdm-env {args.command}: error: {exc}", file=sys.stderr)
            return 2

    return wrapped


def _emit(args, payload: dict, lines: list[str]) -> None:
    if args.json:
        print(json.dumps(payload))
    else:
        print("\n".join(lines))


@_guard
def _steady(args) -> int:
    if args.config == F16:
        return _steady_f16(args)
    from .runs import steady

    st = _settings(args)
    r = steady(args.config, args.mach, math.radians(args.alpha_deg), settings=st)
    d = _discretisation(args, st)
    payload = {"config": args.config, "mach": args.mach, "alpha_deg": args.alpha_deg, **d, "CL": r.CL, "Cm": r.Cm,
               "CDi": r.CDi, "CD_inviscid": r.CD_inviscid}
    _emit(args, payload, [f"CL  = {r.CL:.5f}", f"Cm  = {r.Cm:.5f}", f"CDi = {r.CDi:.5f}", _disc_line(d)])
    return 0


@_guard
def _step(args) -> int:
    if args.config == F16:
        return _step_f16(args)
    if args.input == "alpha_local":
        raise ValueError(f"--input alpha_local is defined for --config {F16} only")
    from .runs import route_name, step

    if args.alpha_deg < 0:
        raise ValueError("step responses are defined for alpha >= 0 (negative alpha by symmetry)")
    settings = _settings(args, args.s_end)
    r = step(args.config, args.input, args.mach, math.radians(args.alpha_deg), settings=settings,
             check_settled=args.require_settled)
    unsettled = _unsettled(r, settings.settle_tol)
    if unsettled:
        print(f"sdm-env fom: warning: the {args.input}-step has not settled on the steady solution by s_end = "
              f"{settings.s_end:g} chords ({unsettled}); run longer (--s-end) for the final values",
              file=sys.stderr)
    d = _discretisation(args, settings)
    payload = {"config": args.config, "input": args.input, "mach": args.mach, "alpha_deg": args.alpha_deg,
               "settled": not unsettled, **d,
               "units": "per rad (alpha, elevator) or per unit qhat (q); s = V t / cbar",
               "s": r.s.tolist(), "CL": r.CL.tolist(), "Cm": r.Cm.tolist(),
               "impulse_CL": r.impulse_CL, "impulse_Cm": r.impulse_Cm,
               "steady_CL": r.steady_CL, "steady_Cm": r.steady_Cm, "route": route_name(args.mach),
               "seconds": r.seconds}
    _emit(args, payload, [f"{args.input}-step at alpha = {args.alpha_deg} deg, M = {args.mach}:",
                          f"  CL(0) = {r.CL[0]:.4f}  CL(end) = {r.CL[-1]:.4f}  (steady {r.steady_CL:.4f})",
                          f"  Cm(0) = {r.Cm[0]:.4f}  Cm(end) = {r.Cm[-1]:.4f}  (steady {r.steady_Cm:.4f})",
                          _disc_line(d)])
    return 0


def _unsettled(r, tol: float) -> str:
    """'' when both coefficients end within ``tol`` of the steady solution (the criterion of
    :func:`sdm_env.fom.runs.step`), else which ones do not and by how much."""
    import numpy as np

    out = []
    for name, arr, ref in (("CL", r.CL, r.steady_CL), ("Cm", r.Cm, r.steady_Cm)):
        scale = max(abs(ref), 0.05 * float(np.max(np.abs(arr))), 1e-3)
        err = abs(arr[-1] - ref) / scale
        if not err <= tol:
            out.append(f"{name} {100 * err:.2g} % off > {100 * tol:g} %")
    return ", ".join(out)


@_guard
def _harmonic(args) -> int:
    if args.config == F16:
        return _harmonic_f16(args)
    from .runs import harmonic

    st = _settings(args)
    r = harmonic(args.config, args.motion, args.mach, args.k, math.radians(args.alpha0_deg),
                 math.radians(args.amplitude_deg), pivot=args.pivot, cycles=args.cycles, settings=st)
    d = _discretisation(args, st)
    # the harmonic run uses a whole number of steps per cycle: its step is at most ds
    d["ds"] = float(r.history.s[1] - r.history.s[0])
    payload = {"config": args.config, "motion": args.motion, "mach": args.mach, "k": args.k, **d,
               "alpha0_deg": args.alpha0_deg, "amplitude_deg": args.amplitude_deg, "pivot": args.pivot,
               "CL_re": r.CL_re, "CL_im": r.CL_im, "Cm_re": r.Cm_re, "Cm_im": r.Cm_im,
               "CL_mean": r.CL_mean, "Cm_mean": r.Cm_mean, "route": r.route, "seconds": r.seconds}
    _emit(args, payload, [f"CL/A = {r.CL_re:.4f} {r.CL_im:+.4f}i   Cm/A = {r.Cm_re:.4f} {r.Cm_im:+.4f}i",
                          f"route: {r.route}",
                          f"damping: CL {r.damping_CL:.4f}, Cm {r.damping_Cm:.4f} (Im/k)  [{r.seconds:.1f} s]",
                          _disc_line(d)])
    return 0


@_guard
def _db_build(args) -> int:
    if args.design.startswith("f16"):
        return _db_build_f16(args)
    from .build import build_database

    if args.scheduler is not None and args.workers is not None:
        raise ValueError("--workers and --scheduler are exclusive (the cluster decides the workers)")
    if args.scheduler is None:
        rep = build_database(args.design, out=args.out, workers=args.workers, cache_dir=args.cache_dir,
                             progress=not args.json)
    else:
        import importlib.util

        from .distributed import dask_executor

        if importlib.util.find_spec("distributed") is None:
            raise ValueError("--scheduler needs dask.distributed: pip install 'sdm-env[distributed]'")
        with dask_executor(args.scheduler, timeout=10.0) as executor:
            rep = build_database(args.design, out=args.out, executor=executor, cache_dir=args.cache_dir,
                                 progress=not args.json)
    payload = {"path": str(rep.path), "computed": rep.computed, "cached": rep.cached, "seconds": rep.seconds}
    line = f"wrote {rep.path} ({rep.computed} samples computed, {rep.cached} from cache, {rep.seconds:.1f} s)"
    _emit(args, payload, [line])
    return 0


@_guard
def _db_info(args) -> int:
    from sdm_env.aero.database import DatabaseError
    from sdm_env.aero.dbinfo import describe_database

    try:
        info = describe_database(args.database)
    except DatabaseError as exc:
        raise ValueError(str(exc)) from None
    if args.json:
        print(json.dumps(info))
    else:
        for k, v in info.items():
            print(f"{k}: {v}")
    return 0


# -- sdm-f16 --------------------------------------------------------------------------------------------------
def _f16_grid(args, s_end: float):
    import numpy as np

    ds = 0.01 if args.ds is None else float(args.ds)
    if ds > s_end:
        raise ValueError(f"--ds ({ds:g}) must not exceed the run length ({s_end:g} chords)")
    return np.arange(int(round(s_end / ds)) + 1) * ds, ds


@_guard
def _steady_f16(args) -> int:
    from . import calibrated as cal

    _check_f16(args)
    st = cal.static(args.mach, math.radians(args.alpha_deg))
    cl, cm, cd = (float(st[k]) for k in ("CL", "Cm", "CD"))
    payload = {"config": F16, "mach": args.mach, "alpha_deg": args.alpha_deg, "CL": cl, "Cm": cm, "CD": cd,
               "x_ref": 0.35, "route": cal.ROUTE, "formulation": cal.FORMULATION}
    _emit(args, payload, [f"CL = {cl:.5f}", f"Cm = {cm:.5f}", f"CD = {cd:.5f}", f"  model: {cal.ROUTE}"])
    return 0


@_guard
def _step_f16(args) -> int:
    import time

    import numpy as np

    from . import calibrated as cal

    _check_f16(args)
    t0 = time.perf_counter()
    s, ds = _f16_grid(args, args.s_end)
    r = cal.step(args.input, args.mach, math.radians(args.alpha_deg), s)
    tol = 0.01
    off = []
    for name, arr, ref in (("CL", r.CL, r.steady_CL), ("Cm", r.Cm, r.steady_Cm)):
        scale = max(abs(ref), 0.05 * float(np.max(np.abs(arr))), 1e-3)
        err = abs(float(arr[-1]) - ref) / scale
        if not err <= tol:
            off.append(f"{name} {100 * err:.2g} % off > {100 * tol:g} %")
    unsettled = ", ".join(off)
    if unsettled and args.require_settled:
        raise ValueError(f"the {args.input}-step has not settled by s_end = {args.s_end:g} chords ({unsettled})")
    if unsettled:
        print(f"sdm-env fom: warning: the {args.input}-step has not settled on the steady solution by s_end = "
              f"{args.s_end:g} chords ({unsettled}); the vortex states relax with tau1 = {cal.TAU1:g} chords: run "
              "longer (--s-end) for the final values", file=sys.stderr)
    payload = {"config": F16, "input": args.input, "mach": args.mach, "alpha_deg": args.alpha_deg,
               "settled": not unsettled, "ds": ds,
               "units": "per rad (alpha, alpha_local, elevator) or per unit qhat (q); s = V t / cbar",
               "s": r.s.tolist(), "CL": r.CL.tolist(), "Cm": r.Cm.tolist(), "impulse_CL": 0.0, "impulse_Cm": 0.0,
               "steady_CL": r.steady_CL, "steady_Cm": r.steady_Cm, "route": cal.ROUTE,
               "formulation": cal.FORMULATION, "seconds": time.perf_counter() - t0}
    _emit(args, payload, [f"{args.input}-step at alpha = {args.alpha_deg} deg, M = {args.mach} ({F16}):",
                          f"  CL(0) = {r.CL[0]:.4f}  CL(end) = {r.CL[-1]:.4f}  (steady {r.steady_CL:.4f})",
                          f"  Cm(0) = {r.Cm[0]:.4f}  Cm(end) = {r.Cm[-1]:.4f}  (steady {r.steady_Cm:.4f})"])
    return 0


@_guard
def _harmonic_f16(args) -> int:
    from . import calibrated as cal

    _check_f16(args)
    if args.ds is not None:
        raise ValueError(f"--ds does not apply to fom harmonic --config {F16} (400 steps per cycle)")
    r = cal.harmonic(args.motion, args.mach, args.k, math.radians(args.alpha0_deg), math.radians(args.amplitude_deg),
                     pivot=args.pivot, cycles=args.cycles)
    payload = {"config": F16, "motion": args.motion, "mach": args.mach, "k": args.k,
               "ds": float(r.history.s[1] - r.history.s[0]), "alpha0_deg": args.alpha0_deg,
               "amplitude_deg": args.amplitude_deg, "pivot": args.pivot, "CL_re": r.CL_re, "CL_im": r.CL_im,
               "Cm_re": r.Cm_re, "Cm_im": r.Cm_im, "CL_mean": r.CL_mean, "Cm_mean": r.Cm_mean, "route": r.route,
               "seconds": r.seconds}
    _emit(args, payload, [f"CL/A = {r.CL_re:.4f} {r.CL_im:+.4f}i   Cm/A = {r.Cm_re:.4f} {r.Cm_im:+.4f}i",
                          f"route: {r.route}",
                          f"damping: CL {r.damping_CL:.4f}, Cm {r.damping_Cm:.4f} (Im/k)  [{r.seconds:.1f} s]"])
    return 0


@_guard
def _db_build_f16(args) -> int:
    from .build_f16 import build_f16_database

    for opt in ("workers", "scheduler", "cache_dir"):
        if getattr(args, opt) is not None:
            raise ValueError(f"--{opt.replace('_', '-')} does not apply to --design {args.design} (no flow solver runs)")
    rep = build_f16_database(args.design, out=args.out, progress=not args.json)
    payload = {"path": str(rep.path), "computed": rep.n_samples + rep.n_holdout, "cached": 0, "seconds": rep.seconds}
    _emit(args, payload, [f"wrote {rep.path} ({rep.n_samples} samples + {rep.n_holdout} hold-out, {rep.seconds:.1f} s)"])
    return 0
