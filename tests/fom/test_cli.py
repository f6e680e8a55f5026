"""The ``sdm-env fom`` and ``sdm-env database`` commands: JSON contracts and clean errors (exit 2)."""

import json
import math
import subprocess
import sys

import pytest

from sdm_env.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_fom_steady_json(capsys):
    out = _json(capsys, ["fom", "steady", "--config", "wing", "--mach", "0.3", "--alpha-deg", "4", "--json"])
    assert set(out) >= {"CL", "Cm", "CDi"}
    a = 4 * 3.141592653589793 / 180
    # between the potential lift (DLM slope 3.246 at M = 0.3) and potential + Polhamus vortex lift (K_v ≤ π)
    assert 3.246 * a * 0.97 < out["CL"] < 3.246 * a + 3.1416 * a * a
    assert out["CDi"] > 0


def test_fom_step_json(capsys):
    out = _json(capsys, ["fom", "step", "--config", "sdm", "--input", "q", "--mach", "0.5", "--alpha-deg", "2",
                         "--s-end", "20", "--json"])
    assert len(out["s"]) == len(out["CL"]) == len(out["Cm"])
    assert out["s"][0] == 0.0 and out["s"][-1] == pytest.approx(20.0)
    assert out["Cm"][-1] == pytest.approx(out["steady_Cm"], rel=0.01)


def test_fom_harmonic_json(capsys):
    out = _json(capsys, ["fom", "harmonic", "--config", "wing", "--motion", "pitch", "--mach", "0.5", "--k", "0.1",
                         "--alpha0-deg", "0", "--amplitude-deg", "1", "--cycles", "2", "--json"])
    assert set(out) >= {"CL_re", "CL_im", "Cm_re", "Cm_im", "seconds", "route"}
    assert out["CL_re"] > 2.5 and out["Cm_im"] < 0
    assert out["route"].startswith("dlm+uvlm")  # M > 0: the doublet-lattice route


def test_database_build_and_info(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = _json(capsys, ["database", "build", "--design", "small", "--out", str(tmp_path / "s.npz"),
                         "--workers", "1", "--json"])
    assert out["computed"] == 5
    info = _json(capsys, ["database", "info", str(tmp_path / "s.npz"), "--json"])
    assert info["n_samples"] == 4 and info["name"] == "sdm-uvlm-small"


@pytest.mark.parametrize("argv", [
    ["fom", "steady", "--config", "wing", "--mach", "0", "--alpha-deg", "2"],
    ["fom", "steady", "--config", "wing", "--mach", "1.0", "--alpha-deg", "2"],
    ["fom", "steady", "--config", "wing", "--mach", "0.5", "--alpha-deg", "30"],
    ["fom", "steady", "--config", "wing", "--mach", "0.5", "--alpha-deg", "2", "--n-chord", "0"],
    ["fom", "step", "--config", "wing", "--input", "alpha", "--mach", "0.5", "--s-end", "1", "--require-settled"],
    ["fom", "step", "--config", "wing", "--input", "elevator", "--mach", "0.5"],
    ["database", "info", "/nonexistent/file.npz"],
])
def test_bad_input_exits_2_without_traceback(argv):
    p = subprocess.run([sys.executable, "-m", "sdm_env", *argv], capture_output=True, text=True, timeout=300, check=False)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert p.stderr.strip()


def _one_line_exit_2(argv, needle):
    p = subprocess.run([sys.executable, "-m", "sdm_env", *argv], capture_output=True, text=True, timeout=120,
                       check=False)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""


_HARM = ["fom", "harmonic", "--config", "wing", "--motion", "pitch", "--mach", "0.5"]


@pytest.mark.parametrize(("extra", "needle"), [
    (["--k", "0.1", "--pivot", "1e9"], "--pivot must lie in [-1, 2]"),
    (["--k", "0.1", "--pivot", "-1.5"], "--pivot must lie in [-1, 2]"),
    (["--k", "0.1", "--pivot", "nan"], "--pivot"),
    (["--k", "1000"], "--k must lie in [0.01, 2]"),  # used to try to allocate 25 GiB
    (["--k", "1e-6"], "--k must lie in [0.01, 2]"),  # used to run 34 s, then fail
    (["--k", "inf"], "--k"),
    (["--k", "0.1", "--cycles", "1000"], "--cycles"),
])
def test_harmonic_ranges_are_checked_before_any_work(extra, needle):
    _one_line_exit_2(_HARM + extra, needle)


def test_harmonic_limits_are_in_the_help(capsys):
    with pytest.raises(SystemExit):
        main([*_HARM[:2], "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "0.01 <= k <= 2" in text and "-1 to 2" in text


@pytest.mark.parametrize(("k", "pivot"), [("0.01", "-1"), ("2", "2")])
def test_harmonic_range_ends_are_legal(capsys, k, pivot):
    # the ends of the documented ranges run (coarse lattice, one cycle: only the validation is under test)
    out = _json(capsys, [*_HARM, "--k", k, "--pivot", pivot, "--cycles", "1", "--n-chord", "2", "--n-span", "2",
                         "--ds", "0.2", "--json"])
    assert out["k"] == float(k) and out["pivot"] == float(pivot)
    assert all(math.isfinite(out[c]) for c in ("CL_re", "CL_im", "Cm_re", "Cm_im"))


def test_unsettled_step_prints_the_transient_with_a_warning():
    argv = ["fom", "step", "--config", "wing", "--input", "alpha", "--mach", "0.5", "--s-end", "5", "--json"]
    p = subprocess.run([sys.executable, "-m", "sdm_env", *argv], capture_output=True, text=True, timeout=120,
                       check=False)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["settled"] is False and out["s"][-1] == pytest.approx(5.0)
    warn = p.stderr.strip().splitlines()
    assert len(warn) == 1 and "warning" in warn[0] and "not settled" in warn[0]
    # the strict check stays available
    _one_line_exit_2([*argv, "--require-settled"], "has not settled")


def test_settled_step_says_so(capsys):
    out = _json(capsys, ["fom", "step", "--config", "wing", "--input", "alpha", "--mach", "0.5", "--s-end", "30",
                         "--json"])
    assert out["settled"] is True
    assert capsys.readouterr().err == ""


def test_database_build_output_and_cache_errors(tmp_path):
    small = ["database", "build", "--design", "small", "--workers", "1"]
    _one_line_exit_2([*small, "--out", str(tmp_path / "missing" / "db.npz")], "does not exist")
    a_file = tmp_path / "cache.txt"
    a_file.write_text("not a folder")
    _one_line_exit_2([*small, "--out", str(tmp_path / "db.npz"), "--cache-dir", str(a_file)], "not a folder")
    _one_line_exit_2([*small, "--out", str(tmp_path / "db.npz"), "--cache-dir", str(a_file / "sub")], "not a folder")
    _one_line_exit_2([*small, "--out", str(tmp_path)], ".npz")
    assert not (tmp_path / "db.npz").exists()


def test_fom_json_states_the_discretisation(capsys):
    # defaults: 12 x 24 panels on the main surface, ds = 1/12; the wing alone has no tail
    out = _json(capsys, ["fom", "steady", "--config", "wing", "--mach", "0.5", "--alpha-deg", "2", "--json"])
    assert (out["n_chord"], out["n_span"], out["n_panels"]) == (12, 24, 288)
    assert out["ds"] == pytest.approx(1.0 / 12.0)
    assert out["increment_refine"] == 1.5  # the nonlinear increment is extrapolated with the 8 x 16 companion
    out = _json(capsys, ["fom", "step", "--config", "sdm", "--input", "alpha", "--mach", "0.5", "--n-chord", "6",
                         "--n-span", "10", "--ds", "0.1", "--s-end", "20", "--json"])
    assert (out["n_chord"], out["n_span"], out["ds"]) == (6, 10, 0.1)
    assert out["n_panels"] == 6 * 10 + 3 * 5  # the tail gets half of the counts
    assert out["increment_refine"] is None  # 6 x 10 has no exactly similar companion at 1.5 (4 x 6.67)
    out = _json(capsys, ["fom", "harmonic", "--config", "wing", "--motion", "plunge", "--mach", "0.5", "--k", "0.3",
                         "--cycles", "1", "--json"])
    assert out["ds"] <= 1.0 / 12.0 + 1e-12 and (out["n_chord"], out["n_span"]) == (12, 24)


# -- the calibrated model (--config sdm-f16); M 0.2 and 0.5 only (one doublet-lattice solution each) ----------
def test_fom_f16_steady_is_the_tables_at_m0(capsys):
    from sdm_env.fom.f16_tables import load_f16_tables

    out = _json(capsys, ["fom", "steady", "--config", "sdm-f16", "--mach", "0.2", "--alpha-deg", "25", "--json"])
    cl, cd, cm = load_f16_tables().wind_coefficients(math.radians(25.0), 0.0, 0.0)
    assert (out["CL"], out["Cm"], out["CD"]) == pytest.approx((float(cl), float(cm), float(cd)), abs=1e-12)
    assert out["config"] == "sdm-f16"


def test_fom_f16_step_json(capsys):
    out = _json(capsys, ["fom", "step", "--config", "sdm-f16", "--input", "alpha_local", "--mach", "0.5",
                         "--alpha-deg", "-5", "--s-end", "60", "--ds", "0.05", "--json"])
    assert out["s"][0] == 0.0 and out["s"][-1] == pytest.approx(60.0) and len(out["CL"]) == len(out["s"])
    assert out["settled"] and out["CL"][-1] == pytest.approx(out["steady_CL"], rel=0.01)


def test_fom_f16_harmonic_json(capsys):
    out = _json(capsys, ["fom", "harmonic", "--config", "sdm-f16", "--motion", "pitch", "--mach", "0.2", "--k", "0.05",
                         "--alpha0-deg", "2", "--amplitude-deg", "1", "--json"])
    assert out["CL_re"] > 2.5 and out["Cm_im"] < 0  # attached flow: lift slope ~3.6/rad, pitch damped


@pytest.mark.parametrize("argv", [
    ["fom", "steady", "--config", "sdm-f16", "--mach", "0.8", "--alpha-deg", "2"],
    ["fom", "steady", "--config", "sdm-f16", "--mach", "0.3", "--alpha-deg", "31"],
    ["fom", "steady", "--config", "sdm-f16", "--mach", "0.3", "--alpha-deg", "-12"],
    ["fom", "steady", "--config", "sdm-f16", "--mach", "0.3", "--alpha-deg", "2", "--n-chord", "4"],
    ["fom", "step", "--config", "sdm", "--input", "alpha_local", "--mach", "0.3"],
    ["database", "build", "--design", "f16", "--out", "x.npz", "--workers", "2"],
])
def test_fom_f16_bad_input_exits_2(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own range checks
        rc = exc.code
    assert rc == 2
    assert "error" in capsys.readouterr().err
