"""phaseplane diagnose: the paper's four variants told apart, undecidable records said so, the CLI.

The records here are the model's own with the moment held over each step (``simulate_record``, the FMI
rule), so diagnose is told so (``held=True``, ``--held-input``): tests/identification/test_diagnose_measured.py
has records of a continuous moment made outside the project."""

import json
import math

import numpy as np
import pytest

from phaseplane import cli
from phaseplane.identification import diagnose as diagnosis
from phaseplane.identification.estimate import prepare_fit_record
from phaseplane.identification.simulator import simulate_record
from phaseplane.noise import sigma_from_power


TABLE1 = {"J": 0.5, "mu": 0.5, "k": 100.0, "alpha_0": 0.01, "M_TK0": 0.2, "M_TS0": 0.25}
VARIANTS = {1: {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}, 2: {"M_TK0": 0.0, "M_TS0": 0.0}, 3: {"alpha_0": 0.0},
            4: {}}
STEP = 2e-3
SIGMA = sigma_from_power(5e-10, STEP)  # the paper's noise at this sample time
OMEGA = 0.5 * math.sqrt(TABLE1["k"] / TABLE1["J"])  # half the natural frequency


def record(params, M_of_t, duration=4.0, seed=1):
    """A noisy record of the system ``params`` driven from rest by the moment ``M_of_t(t)``."""
    t = STEP * np.arange(round(duration / STEP) + 1)
    M = M_of_t(t)
    clean = simulate_record(params, t, M)
    return t, M, clean + np.random.default_rng(seed).normal(0.0, SIGMA, t.size), clean


@pytest.mark.slow
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_the_four_variants_are_told_apart(variant):
    params = {**TABLE1, **VARIANTS[variant]}
    t, M, alpha, _ = record(params, lambda t: np.sin(OMEGA * t), seed=variant)
    report = diagnosis.diagnose(t, M, alpha, held=True)
    assert report["freeplay"] is (params["alpha_0"] > 0.0), report["evidence"]["freeplay"]
    assert report["dry_friction"] is (params["M_TK0"] > 0.0), report["evidence"]["dry_friction"]
    assert all(0.9 < c <= 1.0 for c in report["confidence"].values()), report["confidence"]
    evidence = report["evidence"]
    if params["alpha_0"]:  # the estimate's interval holds the truth
        low, high = evidence["freeplay"]["alpha_0_ci95"]
        assert low <= TABLE1["alpha_0"] <= high
        # the slope change across the dead zone: no spring inside, k outside
        spring = evidence["freeplay"]["restoring_moment"]
        assert abs(spring["slope_inside"]) < 0.2 * TABLE1["k"] and spring["slope_outside"] == pytest.approx(
            TABLE1["k"], rel=0.2)
    if params["M_TK0"]:
        assert evidence["dry_friction"]["M_TK0"] == pytest.approx(TABLE1["M_TK0"], rel=0.1)
    assert evidence["residual_sigma"] == pytest.approx(SIGMA, rel=0.1)  # the best model leaves the noise


def test_motion_inside_the_freeplay_leaves_freeplay_undecided():
    """A small moment swings the wheel within the dead zone only (from the state of its periodic motion
    there, J a'' + mu a' = M): no spring ever acts, so a freeplay (or a missing spring) cannot be seen."""
    params = {**TABLE1, **VARIANTS[2]}
    response = 1.0 / complex(-params["J"] * OMEGA ** 2, OMEGA * params["mu"])  # rad per N.m
    M_w0 = 0.6 * TABLE1["alpha_0"] / abs(response)
    t = STEP * np.arange(2001)
    M = M_w0 * np.cos(OMEGA * t)
    start = {"alpha_start": (M_w0 * response).real, "alpha_dot_start": (1j * OMEGA * M_w0 * response).real}
    clean = simulate_record(params, t, M, **start)
    assert np.max(np.abs(clean)) < TABLE1["alpha_0"]  # the premise
    report = diagnosis.diagnose(t, M, clean + np.random.default_rng(5).normal(0.0, SIGMA, t.size), held=True)
    assert report["freeplay"] is None and report["confidence"]["freeplay"] is None
    reason = report["evidence"]["freeplay"]["reason"]
    assert "missing spring" in reason or "freeplay edges" in reason, reason  # the why: no spring ever acts
    assert any(w.startswith("freeplay: ") for w in report["warnings"]), report["warnings"]
    assert report["dry_friction"] is not True


def test_a_wheel_held_by_static_friction_decides_nothing():
    """|M| < M_TS0 from rest: the angle is pure noise, which no model can attribute."""
    params = {**TABLE1, **VARIANTS[3]}
    t, M, alpha, clean = record(params, lambda t: 0.15 * np.sin(OMEGA * t), duration=2.0)
    assert np.all(clean == 0.0)  # the premise: stuck throughout
    report = diagnosis.diagnose(t, M, alpha, held=True)
    assert report["freeplay"] is None and report["dry_friction"] is None
    assert any("hardly responds" in w for w in report["warnings"]), report["warnings"]


def _input(t, M):
    """A prepared record of the held moment ``M`` (its angle, not used, at rest)."""
    return prepare_fit_record(t, M, np.zeros_like(t), held=True)


def test_sensitivity_tells_a_chaotic_motion_from_a_regular_one():
    """A stiff freeplay system forced at a third of omega_0 is chaotic: nearby motions part a thousandfold
    within 10 s; Table 1's linear system does not amplify a change of J."""
    t = 1e-3 * np.arange(10001)
    chaotic = {"J": 0.3, "mu": 0.4, "k": 200.0, "alpha_0": 0.005, "M_TK0": 0.0, "M_TS0": 0.0}
    state = {"alpha_start": 0.0, "alpha_dot_start": 0.0}
    fit = {"estimates": chaotic, "initial_state": {"estimates": state}}
    growth, horizon = diagnosis._sensitivity(_input(t, 1.5 * np.sin(7.9593 * t)), fit)
    assert growth > 1e3 and 2.0 <= horizon < 8.0, (growth, horizon)
    fit = {"estimates": {**TABLE1, **VARIANTS[1]}, "initial_state": {"estimates": state}}
    growth, horizon = diagnosis._sensitivity(_input(t, np.sin(OMEGA * t)), fit)
    assert growth < 10.0 and horizon == t[-1], (growth, horizon)


COLUMNS = ["--time-column", "t", "--input-column", "M", "--output-column", "alpha"]


@pytest.mark.slow
def test_cli_json_text_and_plot(tmp_path, capsys):
    t, M, alpha, _ = record({**TABLE1, **VARIANTS[2]}, lambda t: np.sin(OMEGA * t), duration=3.0)
    path = tmp_path / "record.csv"
    np.savetxt(path, np.column_stack([t, M, alpha]), delimiter=",", header="t,M,alpha", comments="")
    png = tmp_path / "diagnosis.png"
    argv = ["diagnose", str(path), *COLUMNS, "--held-input", "--workers", "1"]
    assert cli.main([*argv, "--json", "--plot", str(png)]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)  # stdout is the JSON alone; any progress went to stderr
    assert set(report) >= {"freeplay", "dry_friction", "evidence", "confidence", "warnings", "wall_s"}
    assert report["freeplay"] is True and report["dry_friction"] is False
    assert set(report["evidence"]["models"]) == {"linear", "freeplay", "friction", "both"}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli.main([*argv, "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("freeplay: present") and "dry friction: absent" in text


def test_cli_bad_column_is_one_line_and_exit_2(tmp_path, capsys):
    path = tmp_path / "record.csv"
    path.write_text("t,M,alpha\n0,0,0\n0.1,0,0\n")
    assert cli.main(["diagnose", str(path), *COLUMNS[:2], "--input-column", "torque"]) == 2
    err = capsys.readouterr().err
    assert "no column 'torque'" in err and err.count("\n") == 1


@pytest.mark.parametrize("lr, interval, call, phrase", [
    (40.0, (-0.001, 0.005), "absent", "below 5 % of the moment's amplitude"),  # nothing the interval resolves
    (40.0, (0.002, 0.004), "undecided", "below the record's resolution"),  # significant, smaller than resolved
    (15.0, (0.002, 0.004), "undecided", "below the record's resolution"),  # the same short of PRESENT_LR
    (15.0, (0.001, 0.005), "absent", "below 5 % of the moment's amplitude"),  # within 3 standard errors of 0
    (40.0, (-0.001, 0.08), "undecided", "bounds M_TK0 only below 0.08"),  # the interval reaches past it
    (40.0, (0.06, 0.09), "present", "the record needs the dry friction"),
])
def test_the_decision_table_follows_the_interval_and_the_resolution_not_lr_alone(lr, interval, call, phrase):
    """The decision table of module docstring 6 at a resolution of 0.05 N.m."""
    estimate = 0.5 * sum(interval)
    found = diagnosis._decide("dry_friction", lr, estimate, [interval, None], 0.05, None)
    assert found[0] == call and phrase in found[1], found


@pytest.mark.parametrize("stopped, why, call, chaotic, stands", [
    ("friction", "stopped", "present", False, True),  # LR a lower bound: present stands
    ("friction", "stopped", "absent", False, False),  # converging could raise LR past the absent bound
    ("linear", "stopped", "absent", False, True),  # LR an upper bound: absent stands
    ("linear", "stopped", "present", False, False),
    ("friction", "worse than linear", "present", False, False),  # a fit worse than one it contains: nothing
    ("friction", "stopped", "present", True, False),  # chaotic: LR is the smaller of two contexts
])
def test_a_fit_stopped_short_leaves_only_the_calls_it_bounds(stopped, why, call, chaotic, stands):
    """Test "linear -> friction": which calls an unconverged fit can overturn (module docstring 2)."""
    reason = diagnosis._STOPPED_SHORT if why == "stopped" else why
    context = {"unconverged": {stopped: reason}, "chaotic": chaotic}
    found = diagnosis._not_converged({"with": "friction", "without": "linear"}, context, call)
    assert (found is None) is stands, found
