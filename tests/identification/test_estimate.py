"""phaseplane.identification: recovery of known parameters, honest intervals and warnings, bad input."""

import json
import re

import numpy as np
import pytest

from phaseplane import cli
from phaseplane.identification.design import design_input
from phaseplane.identification import estimate
from phaseplane.identification.estimate import identify
from phaseplane.identification.simulator import simulate_record
from phaseplane.noise import sigma_from_power

TABLE1 = {"J": 0.5, "mu": 0.5, "k": 100.0, "alpha_0": 0.01, "M_TK0": 0.2, "M_TS0": 0.25}
STEP = 2e-3
SIGMA = sigma_from_power(5e-10, STEP)  # the paper's noise power at this sample time


def noisy_record(duration, sigma, seed=1, params=TABLE1, **design):
    t, M = design_input(duration, STEP, seed=0, **design)
    clean = simulate_record(params, t, M)
    return t, M, clean + np.random.default_rng(seed).normal(0.0, sigma, t.size), clean


def test_recovers_table1_within_its_own_intervals():
    t, M, alpha, _ = noisy_record(6.0, SIGMA)
    report = identify(t, M, alpha, workers=2, held=True)
    for name, true in TABLE1.items():
        low, high = report["ci95"][name]
        assert low <= true <= high, (name, report["estimates"][name], low, high)
        assert high - low < 0.1 * true, name  # and the record is informative: intervals are tight
    assert report["residual_rms"] == pytest.approx(SIGMA, rel=0.05)
    assert abs(report["residual"]["lag1_autocorrelation"]) < 0.1
    assert report["warnings"] == []
    # The likelihood-ratio region of one parameter: chi2 below F(1, N-p) ~ 3.84 lies inside the interval.
    low, high = report["ci95"]["M_TS0"]
    profile = report["profile"]
    assert min(profile["chi2"]) == 0.0 and max(profile["chi2"]) > 3.84
    assert all(low <= m <= high for m, chi2 in zip(profile["M_TS0"], profile["chi2"]) if chi2 < 3.8)


def test_intervals_widen_in_proportion_to_the_noise():
    known = {name: TABLE1[name] for name in ("alpha_0", "M_TK0", "M_TS0")}
    known.update(alpha_start=0.0, alpha_dot_start=0.0)
    t, M, _, clean = noisy_record(3.0, 0.0)
    noise = np.random.default_rng(3).normal(0.0, 1.0, t.size)
    widths = []
    for sigma in (SIGMA, 4 * SIGMA):
        report = identify(t, M, clean + sigma * noise, fixed=known, workers=1, held=True)
        assert report["estimates"]["k"] == pytest.approx(TABLE1["k"], rel=0.05)  # the right minimum
        widths.append({n: report["ci95"][n][1] - report["ci95"][n][0] for n in ("J", "mu", "k")})
    for name in ("J", "mu", "k"):
        # The linearised interval is proportional to the noise deviation.
        assert 3.0 < widths[1][name] / widths[0][name] < 5.0, (name, widths)


def test_record_inside_the_freeplay_warns_that_k_and_alpha_0_are_not_identifiable():
    t = STEP * np.arange(1501)
    M = 0.3 * (np.sin(17.0 * t) + np.sin(29.0 * t + 1.0))  # fast and zero-mean: small excursions
    clean = simulate_record(TABLE1, t, M)
    assert np.max(np.abs(clean)) < TABLE1["alpha_0"]  # the premise: |alpha| never leaves the dead zone
    alpha = clean + np.random.default_rng(4).normal(0.0, SIGMA, t.size)
    known = {"M_TK0": 0.2, "M_TS0": 0.25, "alpha_start": 0.0, "alpha_dot_start": 0.0}
    report = identify(t, M, alpha, fixed=known, global_iterations=0, workers=1, held=True)
    # Only k*luz(alpha, alpha_0) = 0 is determined: each of the two is flagged, whichever the fit chose.
    flagged = {w.split()[0].rstrip(":") for w in report["warnings"]
               if "not identifiable" in w or "poorly determined" in w}
    assert {"k", "alpha_0"} <= flagged, report["warnings"]


def test_single_frequency_input_warns_that_J_and_k_are_not_separated():
    linear = {"J": 0.5, "mu": 0.5, "k": 100.0, "alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}
    t = STEP * np.arange(6001)
    M = np.sin(5.0 * t)
    alpha = simulate_record(linear, t, M)
    keep = t >= 9.0  # steady state only: the transient would tell J from k
    alpha = alpha[keep] + np.random.default_rng(2).normal(0.0, SIGMA, keep.sum())
    fixed = {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}
    report = identify(t[keep], M[keep], alpha, fixed=fixed, global_iterations=0, workers=1, held=True)
    estimates = report["estimates"]
    # What one frequency does determine: the dynamic stiffness k - J*omega^2 (87.5 N.m/rad here).
    assert estimates["k"] - 25.0 * estimates["J"] == pytest.approx(87.5, rel=0.02)
    assert any("single frequency" in w and "J and k" in w for w in report["warnings"]), report["warnings"]
    assert any(w.startswith(("J and k are correlated", "J: the 95 %")) for w in report["warnings"]), \
        report["warnings"]


def test_progress_goes_to_stderr_and_the_wall_time_to_the_report(monkeypatch, capsys):
    monkeypatch.setattr(estimate, "PROGRESS_DELAY", 0.0)
    t, M, alpha, _ = noisy_record(1.0, SIGMA)
    fixed = {name: TABLE1[name] for name in ("J", "mu", "alpha_0", "M_TK0", "M_TS0")}
    report = identify(t, M, alpha, fixed=fixed, global_iterations=0, progress=True, held=True)
    captured = capsys.readouterr()
    assert captured.out == "" and "identify: least squares" in captured.err
    assert int(re.findall(r"(\d+)run", captured.err)[-1]) > 0  # the simulations it ran
    assert report["wall_s"] > 0.0 and report["wall_s"] >= report["stages"]["seconds"]


@pytest.fixture
def record_csv(tmp_path):
    t, M, alpha, _ = noisy_record(2.0, SIGMA)
    path = tmp_path / "record.csv"
    np.savetxt(path, np.column_stack([t, M, alpha]), delimiter=",", header="t,M,alpha", comments="")
    return path


COLUMNS = ["--time-column", "t", "--input-column", "M", "--output-column", "alpha"]


def test_cli_json_and_plot(record_csv, tmp_path, capsys):
    png = tmp_path / "fit.png"
    fixes = ["J=0.5", "Tlum=0.5", "alpha_0=0.01", "T_kin=0.2", "M_TS0=0.25", "alpha_start=0", "alpha_dot_start=0"]
    code = cli.main(["identify", str(record_csv), *COLUMNS, "--held-input", "--fix", *fixes, "--json", "--plot", str(png),
                     "--global-iterations", "0", "--workers", "1"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) >= {"estimates", "ci95", "correlation", "residual_rms", "warnings"}
    assert report["correlation"]["names"] == ["k"]
    low, high = report["ci95"]["k"]
    assert low <= 100.0 <= high
    assert report["ci95"]["J"] is None and report["estimates"]["J"] == 0.5
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("edit, args, expected", [
    (None, ["--input-column", "torque"], "no column 'torque'"),
    ("swap", [], "strictly increasing"),
    (None, ["--fix", "Q=1"], "unknown parameter 'Q'"),
    (None, ["--fix", "epsilon=1e-3"], "cannot fix epsilon"),
    (None, ["--fix", "J"], "expected NAME=VALUE"),
])
def test_cli_bad_input_is_one_line_and_exit_2(record_csv, capsys, edit, args, expected):
    if edit == "swap":
        lines = record_csv.read_text().splitlines()
        lines[5], lines[6] = lines[6], lines[5]
        record_csv.write_text("\n".join(lines) + "\n")
    code = cli.main(["identify", str(record_csv), *COLUMNS, *args, "--global-iterations", "0"])
    err = capsys.readouterr().err
    assert code == 2
    assert expected in err and err.count("\n") == 1, err
