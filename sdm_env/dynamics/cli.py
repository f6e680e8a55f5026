"""``sdm-env trim``: trim the aircraft in steady level flight and list the linearised longitudinal roots.

The trim is :func:`sdm_env.dynamics.trim.trim` and the linear model :func:`sdm_env.dynamics.trim.linearise`, the
same calls the environments make at reset and in ``linearisation()`` (which the LQR controller designs on), with
the same aircraft (:meth:`AircraftParams.for_aero` of the database, centre of gravity ``x_cg``). The roots are
those of the dynamic states (all but the along-track distance x; the ROM lag states too for the indicial model,
frozen for the quasi-steady one), named by :func:`sdm_env.dynamics.modes.longitudinal_modes`.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import numpy as np

__all__ = ["DEFAULT_X_CG", "trim_report", "main_trim", "register"]

#: the centre of gravity the environments fly with unless told otherwise [fraction of cbar]
DEFAULT_X_CG = 0.35
AERO_MODELS = ("indicial", "quasi_steady")


def _default_database() -> str:
    from sdm_env.aero.registry import DEFAULT_DATABASE

    return DEFAULT_DATABASE


def trim_report(mach: float, altitude: float, x_cg: float = DEFAULT_X_CG, database: str | None = None,
                aero_model: str = "indicial") -> dict:
    """Trim at (``mach``, ``altitude`` [m]) and analyse the linear model; returns a JSON-serialisable dict.

    Raises:
        ValueError naming the option (``--mach``, ``--altitude``, ``--x-cg``, ``--database``, ``--aero-model``)
        for bad input or a condition that does not trim.
    """
    from sdm_env.aero.registry import DEFAULT_DATABASE
    from sdm_env.dynamics.aero_model import load_aero
    from sdm_env.dynamics.core import ITH, N_RIGID, AircraftParams, state_names
    from sdm_env.dynamics.modes import longitudinal_modes, mode_summary
    from sdm_env.dynamics.trim import TrimError, linearise, trim

    database = DEFAULT_DATABASE if database is None else str(database)
    if aero_model not in AERO_MODELS:
        raise ValueError(f"--aero-model must be one of {', '.join(AERO_MODELS)}, got {aero_model!r}")
    for name, v in (("--mach", mach), ("--altitude", altitude), ("--x-cg", x_cg)):
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    if altitude < 0.0:
        raise ValueError(f"--altitude must be >= 0 m, got {altitude:g}")
    if not 0.2 <= x_cg <= 0.45:
        raise ValueError(f"--x-cg must lie in [0.2, 0.45] (fraction of cbar, the environments' range), got {x_cg:g}")
    try:
        aero = load_aero(database)
    except (KeyError, FileNotFoundError, OSError, ValueError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        raise ValueError(f"--database {database!r}: {msg}") from None
    lo, hi = aero.mach_range
    if not lo - 1e-12 <= mach <= hi + 1e-12:
        raise ValueError(f"--mach {mach:g} must lie inside the database {database!r} Mach range [{lo:g}, {hi:g}]")
    params = AircraftParams.for_aero(aero, x_cg=float(x_cg), aero_model=aero_model)
    where = f"--mach {mach:g} --altitude {altitude:g}"
    try:
        tr = trim(float(mach), float(altitude), params, aero.tables, aero.n_lag)
    except TrimError as exc:
        from sdm_env.dynamics.atmosphere import isa

        rho, a = isa(float(altitude))[:2]
        cl = params.mass * params.g / (0.5 * rho * (mach * a) ** 2 * params.S)
        raise ValueError(f"{where}: the aircraft does not trim in level flight (it needs C_L = W/(q S) = {cl:.3f}): "
                         f"{exc}") from None
    if abs(tr.alpha) > aero.alpha_max:
        raise ValueError(f"{where}: the trim angle of attack {math.degrees(tr.alpha):.2f} deg leaves the database "
                         f"{database!r} alpha range (+-{math.degrees(aero.alpha_max):.1f} deg)")
    lin = linearise(tr.state, tr.control, params, aero.tables)
    n_dyn = tr.state.size if aero_model == "indicial" else N_RIGID
    modes = longitudinal_modes(lin.A, range(n_dyn))
    lam = modes["eigenvalues"]
    order = np.lexsort((lam.imag, lam.real))
    names = state_names(aero.n_lag)
    kinds = modes["kind"]

    def named(k):
        s = mode_summary(lam[modes[k]])
        part = modes["participation"][:, modes[k][0]]
        s["participation"] = {names[j]: float(part[i]) for i, j in enumerate(modes["states"]) if part[i] >= 0.01}
        return s

    out: dict[str, Any] = {
        "mach": float(tr.mach), "altitude_m": float(tr.altitude), "x_cg": float(x_cg), "database": database,
        "aero_model": aero_model,
        "alpha_deg": math.degrees(tr.alpha), "elevator_deg": math.degrees(tr.de), "throttle": float(tr.throttle),
        "thrust_N": float(tr.thrust), "airspeed_m_s": float(tr.airspeed),
        "theta_deg": math.degrees(float(tr.state[ITH])), "trim_residual": float(tr.residual),
        "states": [names[j] for j in modes["states"]],
        "eigenvalues": [[float(lam[k].real), float(lam[k].imag)] for k in order],
        "eigenvalue_kinds": [kinds[k] for k in order],
        "modes": {"short_period": named("short_period"), "phugoid": named("phugoid")},
    }
    if aero_model == "indicial":
        lag = [lam[k] for k in range(lam.size) if kinds[k] == "lag"]
        out["lag_roots"] = {"n_lag_states": int(aero.n_lag), "count": len(lag),
                            "real_min": float(min(r.real for r in lag)) if lag else None,
                            "real_max": float(max(r.real for r in lag)) if lag else None,
                            "max_abs_imag": float(max(abs(r.imag) for r in lag)) if lag else None}
    unstable = [k for k in ("short_period", "phugoid") if out["modes"][k]["unstable"]]
    unstable += sorted({kinds[k] for k in range(lam.size) if lam[k].real > 1e-7 and kinds[k] not in unstable})
    out["unstable"] = bool(unstable)
    out["unstable_modes"] = unstable
    return out


def _fmt_root(r) -> str:
    re, im = r
    return f"{re:+.4f}" if im == 0.0 else f"{re:+.4f} {'+' if im >= 0 else '-'} {abs(im):.4f}j"


def format_report(rep: dict) -> str:
    """The readable table printed without ``--json``."""
    lines = [
        f"Trim  M {rep['mach']:.3f}  h {rep['altitude_m']:.0f} m  x_cg {rep['x_cg']:.3f} cbar  "
        f"database {rep['database']}  aero model {rep['aero_model']}",
        f"  alpha      {rep['alpha_deg']:9.4f} deg     airspeed {rep['airspeed_m_s']:9.3f} m/s",
        f"  elevator   {rep['elevator_deg']:9.4f} deg     theta    {rep['theta_deg']:9.4f} deg",
        f"  throttle   {rep['throttle']:9.4f}         thrust   {rep['thrust_N']:9.1f} N",
        "",
        "Modes",
    ]
    for name in ("short_period", "phugoid"):
        m = rep["modes"][name]
        roots = ", ".join(_fmt_root(r) for r in m["roots"][:1 if not m["real"] else 2])
        if m["real"]:
            detail = "real roots, tau " + ", ".join("inf" if t is None else f"{t:.3g} s" for t in m["time_constants_s"])
        else:
            detail = f"omega_n {m['omega_n']:.4f} rad/s  zeta {m['zeta']:.4f}  period {m['period_s']:.2f} s"
        flag = "  UNSTABLE" if m["unstable"] else ""
        lines.append(f"  {name.replace('_', ' '):13s} {roots:28s} {detail}{flag}")
    if "lag_roots" in rep:
        lr = rep["lag_roots"]
        if lr["count"]:
            lines.append(f"  ROM lags      {lr['count']} roots (of {lr['n_lag_states']} lag states), real part "
                         f"{lr['real_min']:.4g} .. {lr['real_max']:.4g} 1/s")
    lines += ["", "Eigenvalues (1/s; the ROM lag roots summarised above, all in the JSON output)"]
    for r, k in zip(rep["eigenvalues"], rep["eigenvalue_kinds"]):
        if k != "lag":
            lines.append(f"  {_fmt_root(r):30s} {k.replace('_', ' ')}")
    if rep["unstable"]:
        lines.append(f"\nUnstable: {', '.join(rep['unstable_modes'])}")
    return "\n".join(lines) + "\n"


def main_trim(args) -> int:
    rep = trim_report(args.mach, args.altitude, args.x_cg, args.database, args.aero_model)
    if args.json:
        json.dump(rep, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(format_report(rep))
    return 0


def register(subparsers) -> None:
    """Add the ``trim`` subcommand to an argparse ``subparsers`` object."""
    p = subparsers.add_parser(
        "trim", help="trim in level flight and list the linearised longitudinal modes",
        description=("Trim the aircraft in steady level flight (the environments' trim) and print the eigenvalues "
                     "of the linearised longitudinal dynamics, including the ROM lag states, with the short-period "
                     "and phugoid roots named by their eigenvectors."))
    p.add_argument("--mach", type=float, required=True, help="Mach number (inside the database's Mach range)")
    p.add_argument("--altitude", type=float, required=True, help="altitude [m], >= 0")
    p.add_argument("--x-cg", dest="x_cg", type=float, default=DEFAULT_X_CG,
                   help=f"centre of gravity [fraction of cbar] (default {DEFAULT_X_CG}, as the environments)")
    p.add_argument("--database", default=None, metavar="NAME_OR_PATH",
                   help=f"aerodynamic database (default: the environments' default, {_default_database()})")
    p.add_argument("--aero-model", dest="aero_model", default="indicial", choices=list(AERO_MODELS))
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=main_trim)
