"""The paper's experiment set on a shortened configuration: its qualitative results, asserted on numbers.

Expected values come from the closed-form linear model and Table 1, not from
the code under test.
"""

import io
import json
import math

import numpy as np
import pytest

from phaseplane.records import read_record
from phaseplane.studies.paper import PaperConfig, run_paper

J, MU, K, M_W0, OMEGA = 0.5, 0.5, 100.0, 1.0, 1.0  # Table 1
ALPHA_0, M_TS0 = 0.01, 0.2
CONFIG = PaperConfig(fine_periods=1, fine_per_period=1024, coarse_per_period=256, transient_periods=10,
                     map_periods=20, t_plot=1.0, free_t_stop=4.0, free_step=2e-3, zoom=(3.0, 3.5))

# Every test reads the paper's experiment set, run twice (about a minute on two loaded cores).
pytestmark = pytest.mark.slow


def closed_form():
    """Variant 1 steady amplitude B (rad) and lag (rad): G0, omega_0, xi, r."""
    omega_0, xi = math.sqrt(K / J), 0.5 * MU / math.sqrt(J * K)
    r = OMEGA / omega_0
    return (M_W0 / K) / math.sqrt((1 - r**2) ** 2 + (2 * xi * r) ** 2), math.atan2(2 * xi * r, 1 - r**2)


@pytest.fixture(scope="module")
def paper_runs(fmu_path, tmp_path_factory):
    """Two runs of the same experiment set into two directories, their summaries and progress logs."""
    runs = []
    for name in ("a", "b"):
        out, log = tmp_path_factory.mktemp(name), io.StringIO()
        run_paper(out, fmu_path, CONFIG, workers=2, log=log)
        runs.append((out, json.loads((out / "summary.json").read_text()), log.getvalue()))
    return runs


@pytest.fixture(scope="module")
def runs(paper_runs):
    return {(r["variant"], r["experiment"]): r for r in paper_runs[0][1]["runs"]}


def test_same_command_same_bytes(paper_runs):
    (a, _, log), (b, _, _) = paper_runs
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    assert len([n for n in names if n.endswith(".csv")]) == 12
    for stem in ("fig10_noise", "fig11_free", "fig12_forced", "fig13_forced_noise"):
        assert {f"{stem}.png", f"{stem}.svg"} <= set(names)
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert "[8/8]" in log and "fig13_forced_noise" in log


def test_variant1_forced_is_the_linear_ellipse(runs):
    B, lag = closed_form()
    readings = runs[1, "forced"]["readings"]
    assert readings["poincare"]["classification"] == "period-1"
    assert readings["first_harmonic"]["amplitude"] == pytest.approx(B, rel=1e-6)
    assert readings["first_harmonic"]["phase"] == pytest.approx(lag, rel=1e-5)
    # polygon of 256 samples per period: area low by (2 pi/256)^2/6 = 1e-4
    assert readings["loop_area"] == pytest.approx(math.pi * M_W0 * B * math.sin(lag), rel=3e-4)


def _eq13_residual(run, out):
    """RMS of paper eq. (13) on the steady Lissajous points, against the linear model's ellipse."""
    record = read_record(out / run["csv"], ["time", "M_w", "alpha"])
    steady = record["time"] >= CONFIG.transient_periods * 2 * math.pi / OMEGA
    w, y = record["M_w"][steady], record["alpha"][steady]
    B, lag = closed_form()
    s = math.sin(lag)
    residual = (y / (B * s)) ** 2 - 2 * y * w * math.cos(lag) / (B * M_W0 * s**2) + (w / (M_W0 * s)) ** 2 - 1
    return float(np.sqrt(np.mean(residual**2)))


def test_freeplay_and_friction_deform_the_ellipse(runs, paper_runs):
    out = paper_runs[0][0]
    assert _eq13_residual(runs[1, "forced"], out) < 1e-6
    for variant in (2, 3, 4):
        assert _eq13_residual(runs[variant, "forced"], out) > 100.0


def test_loop_area_is_first_harmonic_dissipation(runs):
    for variant in (1, 2, 3, 4):
        readings = runs[variant, "forced"]["readings"]
        assert readings["loop_area"] == pytest.approx(readings["loop_area_first_harmonic"], rel=3e-4)


def test_variant4_free_vibration_stops_in_resting_band(runs):
    rest = runs[4, "free"]["rest"]
    assert rest["stuck_end"] and 0.0 < rest["t_stop"] < CONFIG.free_t_stop
    assert abs(rest["alpha_end"]) <= ALPHA_0 + M_TS0 / K
    rest3 = runs[3, "free"]["rest"]
    assert rest3["stuck_end"] and abs(rest3["alpha_end"]) <= M_TS0 / K


def test_noise_leaves_first_harmonic_within_its_error(runs):
    sigma = math.sqrt(5e-10 / (2 * math.pi / OMEGA / CONFIG.fine_per_period))
    n = CONFIG.map_periods * CONFIG.coarse_per_period  # samples in the steady window
    error = sigma * math.sqrt(2 / n)  # standard error of each Fourier coefficient
    for variant in (1, 2, 3, 4):
        clean, noisy = runs[variant, "forced"], runs[variant, "forced_noise"]
        assert noisy["noise_sigma"] == pytest.approx(sigma)
        b_clean = clean["readings"]["first_harmonic"]["amplitude"]
        b_noisy = noisy["readings"]["first_harmonic"]["amplitude"]
        assert abs(b_noisy - b_clean) < 5 * error
        phase = noisy["readings"]["first_harmonic"]["phase"] - clean["readings"]["first_harmonic"]["phase"]
        assert abs(phase) < 5 * error / b_clean
        assert noisy["energy_residual"] == clean["energy_residual"]  # noise does not act on the model


def test_energy_balance_holds(runs):
    for run in runs.values():
        assert run["energy_residual"] < 1e-9


def test_report_and_readings_agree_for_every_variant(runs, paper_runs):
    from phaseplane.analysis.readings import map_summary

    report = (paper_runs[0][0] / "report.md").read_text()
    for variant in (1, 2, 3, 4):
        for experiment in ("forced", "forced_noise"):
            readings = runs[variant, experiment]["readings"]
            strobe, K = readings["poincare"], readings["chaos_01"]
            assert f"| {variant} | {experiment} | {map_summary(readings).split(',')[0]} |" in report
            # the label and the numbers never contradict each other
            if strobe["classification"].startswith("period-"):
                assert strobe["period"] == strobe["distinct"] == int(strobe["classification"][7:]) and K is None
            else:
                assert strobe["period"] is None
            assert (strobe["classification"] == "undetermined") == bool(strobe["reason"])
    # Table 1 with friction, clean and noisy: period-1 (the paper's reading of variants 3 and 4)
    for variant in (1, 3, 4):
        for experiment in ("forced", "forced_noise"):
            assert runs[variant, experiment]["readings"]["poincare"]["classification"] == "period-1"
