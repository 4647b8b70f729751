"""phaseplane.identification: recovery of known parameters, honest intervals and warnings, bad input."""

import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import measured_records as mr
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


# --- measured records: a continuous moment sampled, sensor artefacts (tests/measured_records.py, scipy) ---

MEASURED = {"J": 0.2, "mu": 0.3, "k": 200.0, "alpha_0": 0.01, "M_TK0": 0.3, "M_TS0": 0.4}
OMEGA = 0.8 * math.sqrt(MEASURED["k"] / MEASURED["J"])


def measured(artefacts, omega_h=0.05, duration=6.0, two_sine=True):
    moment = mr.two_sine((2.0, 1.0), (OMEGA, 1.7 * OMEGA), (0.0, 1.0)) if two_sine else mr.sine(3.0, OMEGA)
    return mr.measure(mr.motion(MEASURED, moment, omega_h / OMEGA, duration), artefacts, seed=1)


def test_the_guess_is_not_blurred_by_gaps():
    """Two gaps of a tenth of the record each: the equation-error guess of a linear wheel within 3 %."""
    linear = {**MEASURED, "alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}
    moment = mr.two_sine((2.0, 1.0), (OMEGA, 1.7 * OMEGA), (0.0, 1.0))
    rec = mr.measure(mr.motion(linear, moment, 0.05 / OMEGA, 6.0), [mr.white(0.01), mr.gaps(2, 0.1)], seed=1)
    record = estimate.prepare_fit_record(rec.time, rec.M, rec.alpha)
    assert np.sum(np.diff(record.t) > 1.5 * rec.sample_time) == 2
    guess = estimate.equation_error_guess(record, {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0})
    for name in ("J", "mu", "k"):
        assert guess[name] == pytest.approx(linear[name], rel=0.03), name


def test_a_record_gapped_more_often_than_the_guess_s_window_still_gets_a_guess():
    """Six samples missing in every hundred, the window a period of 125 samples: every window holds a gap,
    and the guess uses them all (J within a factor 3, not the floor of a guess made of no rows)."""
    linear = {**MEASURED, "alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}
    rec = mr.measure(mr.motion(linear, mr.sine(2.0, OMEGA), 0.05 / OMEGA, 6.0), [mr.white(0.01)], seed=1)
    keep = np.arange(rec.time.size) % 100 < 94
    record = estimate.prepare_fit_record(rec.time[keep], rec.M[keep], rec.alpha[keep])
    assert len(record.gaps) == 30
    guess = estimate.equation_error_guess(record, {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0})
    assert linear["J"] / 3.0 < guess["J"] < 3.0 * linear["J"], guess["J"]


def test_the_guess_of_static_friction_leaves_the_inertia_out():
    """A wheel swung at 0.8 omega_0 through velocity reversals, where J a'' is largest: the guess of M_TS0
    from the moment at rest and at reversals within 30 % of the truth (with the inertia counted in: 26 times)."""
    friction = {"J": 0.3, "mu": 0.5, "k": 100.0, "alpha_0": 0.0, "M_TK0": 0.1, "M_TS0": 0.13}
    omega = 0.8 * math.sqrt(friction["k"] / friction["J"])
    rec = mr.measure(mr.motion(friction, mr.sine(2.0, omega), 2e-3, 6.0, t_start=1.0), [mr.white(0.003)], seed=1)
    guess = estimate.equation_error_guess(estimate.prepare_fit_record(rec.time, rec.M, rec.alpha), {"alpha_0": 0.0})
    assert guess["M_TK0"] + guess["delta"] == pytest.approx(friction["M_TS0"], rel=0.3)


def test_a_sine_with_a_third_of_its_rows_missing_is_fitted_whole():
    """20 gaps of 50 rows in every 150: the moment is still read as one sine (its spectrum on the grid of the
    step, the gaps at 0; as if evenly spaced the line read 2/3 of its frequency and only the longest stretch,
    100 rows, was fitted), and the fit of all 2037 rows finds the wheel."""
    wheel = {**MEASURED, "M_TK0": 0.0, "M_TS0": 0.0}
    rec = mr.measure(mr.motion(wheel, mr.sine(2.0, OMEGA), 0.05 / OMEGA, 6.0), [mr.white(0.01)], seed=1)
    keep = np.arange(rec.time.size) % 150 < 100
    report = identify(rec.time[keep], rec.M[keep], rec.alpha[keep], fixed={"M_TK0": 0.0, "M_TS0": 0.0})
    assert report["record"]["input"]["lines"] == [pytest.approx(OMEGA, rel=1e-6)]
    assert report["residual"]["samples"] == np.count_nonzero(keep) and len(report["record"]["gaps"]) == 20
    for name in ("J", "k", "alpha_0"):
        assert report["estimates"][name] == pytest.approx(wheel[name], rel=0.1), name


def test_the_guess_follows_a_fast_swing():
    """An 8 Hz swing read by a 12-bit-per-revolution encoder: the modulating function spans one period of it
    (over 0.3 s, two periods, the guess of J was 150 times too small)."""
    fast = {"J": 0.055, "mu": 0.2, "k": 234.0, "alpha_0": 0.02, "M_TK0": 0.0, "M_TS0": 0.0}
    omega = 0.74 * math.sqrt(fast["k"] / fast["J"])
    true = mr.motion(fast, mr.sine(10.0, omega), 5.3e-4, 4.0, t_start=0.5)
    rec = mr.measure(true, [mr.encoder(12, 2.0 * math.pi)], seed=1)
    guess = estimate.equation_error_guess(estimate.prepare_fit_record(rec.time, rec.M, rec.alpha),
                                          {"M_TK0": 0.0, "M_TS0": 0.0})
    for name in ("J", "k", "alpha_0"):
        assert guess[name] == pytest.approx(fast[name], rel=0.2), (name, guess[name])


def test_a_sampled_continuous_moment_is_identified_within_its_intervals_at_chi2_about_n():
    rec = measured([mr.white(0.01)], omega_h=0.1)
    report = identify(rec.time, rec.M, rec.alpha)
    n = report["residual"]["samples"]
    assert report["converged"] and report["record"]["input"]["kind"] == "lines"
    assert abs(report["chi2"] - n) < 4.0 * math.sqrt(2.0 * n), report["chi2"]
    for name in ("J", "mu", "k", "alpha_0", "M_TK0"):
        low, high = report["ci95"][name]
        assert low <= MEASURED[name] <= high, (name, report["estimates"][name], low, high)
    # the same record fitted with the held rule: the model error goes into the parameters
    held = identify(rec.time, rec.M, rec.alpha, held=True)
    assert held["chi2"] - n > 10.0 * math.sqrt(2.0 * n)


def test_coloured_noise_is_whitened_so_chi2_counts_independent_innovations():
    """AR(1) noise of correlation time 10 samples: the sum of whitened residuals is about N at the fit."""
    h = 0.05 / OMEGA
    rec = measured([mr.ar1(0.01, 10 * h)])
    report = identify(rec.time, rec.M, rec.alpha)
    n = report["residual"]["samples"]
    assert report["record"]["noise"]["kind"] == "ar1"
    assert report["residual"]["effective_samples"] < 0.2 * n
    assert abs(report["chi2"] - n) < 6.0 * math.sqrt(2.0 * n), report["chi2"]
    assert abs(report["residual"]["lag1_autocorrelation"]) < 0.1
    for name in ("J", "k"):
        low, high = report["ci95"][name]
        assert low <= MEASURED[name] <= high, (name, report["estimates"][name], low, high)


def test_outliers_are_left_out_and_a_gap_is_simulated_through():
    rec = measured([mr.white(0.01), mr.gaps(1, 0.05), mr.outliers(3, 20.0)])
    report = identify(rec.time, rec.M, rec.alpha)
    assert any("3 outliers left out" in w for w in report["warnings"]), report["warnings"]
    assert len(report["record"]["gaps"]) == 1
    n = report["residual"]["samples"]
    assert abs(report["chi2"] - n) < 4.0 * math.sqrt(2.0 * n), report["chi2"]
    assert report["estimates"]["k"] == pytest.approx(MEASURED["k"], rel=0.01)


def _degenerate(case):
    rec = measured([mr.white(0.01)], two_sine=False, duration=3.0)
    t, M, alpha = rec.time, rec.M, rec.alpha.copy()
    if case == "outlier 1e308":
        alpha[200] = 1e308
    return {"outlier 1e308": (t, M, alpha), "3 rows": (t[:3], M[:3], alpha[:3]),
            "alpha identically 0": (t, M, 0.0 * alpha), "times near 1e300": (t + 1e300, M, alpha),
            "step 1e-300 s": (1e-300 * t, M, alpha), "zero input": (t, 0.0 * M, alpha),
            "alpha all NaN": (t, M, np.full(t.size, np.nan))}[case]


@pytest.mark.parametrize("case, message", [
    ("3 rows", "the record has 3 samples; a reading needs at least 20"),
    ("alpha identically 0", "alpha is constant"),
    ("times near 1e300", "subtract the clock's origin"),
    ("step 1e-300 s", "are the times in seconds?"),
    ("zero input", "only ratios to J are determined"),
    ("alpha all NaN", "rows of finite values"),
])
def test_degenerate_records_are_refused_in_one_line_at_once(case, message):
    started = time.perf_counter()
    with pytest.raises(ValueError, match=re.escape(message)) as error:
        identify(*_degenerate(case))
    assert "\n" not in str(error.value) and time.perf_counter() - started < 5.0


def test_an_outlier_of_1e308_is_left_out_and_the_fit_is_honest():
    started = time.perf_counter()
    report = identify(*_degenerate("outlier 1e308"), profile=False)
    assert time.perf_counter() - started < 60.0
    assert report["warnings"][0].startswith("alpha: 1 outlier left out")
    assert report["converged"] and report["estimates"]["k"] == pytest.approx(MEASURED["k"], rel=0.01)


def test_a_gap_of_days_leaves_the_longest_stretch_fitted_at_once():
    """Two halves 1e6 s apart (a day's gap at 2 ms would be 4e7 steps of grid): the fit of the longest stretch,
    no spectrum of the whole span."""
    rec = measured([mr.white(0.01)], two_sine=False, duration=3.0)
    t = rec.time.copy()
    t[t.size // 2:] += 1e6
    started = time.perf_counter()
    report = identify(t, rec.M, rec.alpha, profile=False)
    assert time.perf_counter() - started < 30.0
    assert report["residual"]["samples"] == t.size - t.size // 2
    assert any("only the longest stretch" in w for w in report["warnings"]), report["warnings"]


def test_zero_input_with_J_known_fits_the_free_vibration_quickly():
    t, M, alpha = _degenerate("zero input")
    report = identify(t, M, alpha, fixed={"J": MEASURED["J"]}, time_limit=50.0)
    assert report["wall_s"] < 60.0
    assert any("the input is zero" in w for w in report["warnings"])


def test_the_wall_time_bound_stops_the_fit_with_its_best_point_and_says_so():
    rec = measured([mr.white(0.01)])
    # a bound far below the fit's time on any machine (a whole fit of this record takes about 0.5 s)
    report = identify(rec.time, rec.M, rec.alpha, time_limit=0.02)
    assert not report["converged"] and "wall-time bound of 0.02 s" in report["warnings"][0]
    assert report["wall_s"] < 15.0 and all(np.isfinite(list(report["estimates"].values())))


@pytest.mark.parametrize("option, value", [("local_evaluations", 0), ("time_limit", -1.0), ("global_window", np.nan),
                                           ("global_iterations", 1.5)])
def test_bad_options_are_one_line_value_errors(option, value):
    t, M, alpha, _ = noisy_record(1.0, SIGMA)
    with pytest.raises(ValueError, match=option):
        identify(t, M, alpha, held=True, **{option: value})


def test_ctrl_c_stops_identify_with_workers_within_a_second(tmp_path):
    """A terminal's Ctrl-C to the command and its worker processes: one line, exit 130, no process left."""
    t, M, alpha, _ = noisy_record(60.0, SIGMA)  # a record long enough that the fit is still running at the signal
    record_csv = tmp_path / "long.csv"
    np.savetxt(record_csv, np.column_stack([t, M, alpha]), delimiter=",", header="t,M,alpha", comments="")
    command = [sys.executable, "-m", "phaseplane", "identify", str(record_csv), *COLUMNS, "--held-input",
               "--workers", "2", "--no-progress", "--global-iterations", "200"]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
    time.sleep(4.0)
    sent = time.monotonic()
    os.killpg(child.pid, signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert time.monotonic() - sent < 2.0
    assert child.returncode in (130, -signal.SIGINT) and err == "phaseplane: interrupted\n", (child.returncode, err)
    for _ in range(20):
        try:
            os.killpg(child.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("worker processes left behind")
