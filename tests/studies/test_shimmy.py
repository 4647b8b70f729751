"""The shimmy study (phaseplane.shimmy): its table, orbit, critical speed and readings, against the linear
system's own eigenvalues, and its refusals."""

import math

import numpy as np
import pytest

import phaseplane
from phaseplane.studies.shimmy_settings import ShimmySettings

SETTINGS = ShimmySettings(step=1e-3, t_stop=4.0, readings_t_stop=4.0, readings_cycles=10)
J, MU, K, K_T, E, SIGMA = 0.5, 0.5, 100.0, 100.0, 0.03, 0.1


def eigenvalue(V):
    A = np.array([[0.0, 1.0, 0.0], [-K / J, -MU / J, -K_T / J], [V / SIGMA, -E / SIGMA, -V / SIGMA]])
    w = np.linalg.eigvals(A)
    return w[np.argmax(np.where(w.imag > 0, w.real, -np.inf))]


@pytest.fixture(scope="module")
def study(fmu_path, tyre_fmu_path):
    return phaseplane.shimmy((10.0, 40.0), variants=(1, 3), amplitudes=(0.02,), readings_speeds=(10.0, 40.0),
                             settings=SETTINGS, pendulum_fmu=fmu_path, tyre_fmu=tyre_fmu_path, workers=0)


def _rows(study):
    return {(row["variant"], row["V"]): row for row in study.runs.to_pylist()}


@pytest.mark.slow
def test_each_run_says_what_the_wheel_did(study):
    rows = _rows(study)
    # variant 3 from 20 mrad: above dry friction's threshold at 10 m/s (17 mrad), below it at 40 m/s
    assert [rows[key]["motion"] for key in sorted(rows)] == ["growing", "decaying", "growing", "rests"]
    for V in (10.0, 40.0):
        assert rows[1, V]["linear_growth_rate"] == pytest.approx(eigenvalue(V).real, rel=1e-12)
        assert rows[1, V]["growth_rate"] == pytest.approx(eigenvalue(V).real, rel=0.02)
        assert rows[1, V]["frequency"] == pytest.approx(eigenvalue(V).imag, rel=1e-3)
    # 4 s at 0.734 1/s: the largest swing of the last cycles some 17 times the start angle
    assert 12 * 0.02 < rows[1, 10.0]["end_amplitude"] < 20 * 0.02 and math.isnan(rows[1, 10.0]["amplitude"])
    # friction (0.2 N.m) holds the wheel: it rests where the spring and the relaxed tyre cannot move it
    assert abs(rows[3, 40.0]["alpha_end"]) <= 0.2 / (K + K_T) and rows[3, 40.0]["error"] == ""


@pytest.mark.slow
def test_the_critical_speed_is_found_beside_the_eigenvalues(study):
    critical = study.critical_speed
    assert critical["eigenvalues"] == pytest.approx([0.0541673, 25.845833], rel=1e-6)
    (found,) = critical["cosimulation"]  # one sign change in the sweep: between 10 and 40 m/s
    assert found == pytest.approx(25.845833, rel=0.006)  # Gauss-Seidel at 1e-3 s: +0.44 %
    assert critical["relative_error"][0] == pytest.approx((found - 25.845833) / 25.845833, rel=1e-5)


@pytest.mark.slow
def test_the_orbit_holds_the_last_turning_points_and_the_rest_angle(study):
    orbit = study.orbit.to_pylist()
    at_rest = [p["alpha"] for p in orbit if (p["variant"], p["V"]) == (3, 40.0)]
    assert at_rest == [_rows(study)[3, 40.0]["alpha_end"]]
    decaying = [abs(p["alpha"]) for p in orbit if (p["variant"], p["V"]) == (1, 40.0)]
    assert len(decaying) == 2 * SETTINGS.end_cycles and max(decaying) < 0.02


@pytest.mark.slow
def test_a_readings_run_is_read_at_the_shimmy_frequency(study):
    linear, _, _, friction = study.readings
    assert (linear["variant"], linear["V"], linear["motion"]) == (1, 10.0, "growing")
    analysis = linear["analysis"]
    assert analysis["omega"] == pytest.approx(eigenvalue(10.0).imag, rel=1e-3)
    # the tyre feeds the growing shimmy: the loop of M_tyre against alpha encloses positive work
    assert analysis["loop_area"] > 0 and analysis["poincare"]["classification"] == "undetermined"
    assert set(linear["record"]) == {"time", "alpha", "alpha_dot", "M_tyre", "beta"}
    # at rest within 3 s: the few cycles before it read as an approach, not an orbit
    assert (friction["variant"], friction["V"], friction["motion"]) == (3, 40.0, "rests")
    assert friction["record"]["time"][-1] < SETTINGS.readings_t_stop
    assert friction["analysis"]["poincare"]["reason"].startswith("still settling")


@pytest.mark.parametrize("kwargs, message", [
    ({"speeds": (-1.0,)}, "speeds must be >= 0"),
    ({"amplitudes": (0.0,)}, "start angles must be non-zero"),
    ({"speeds": ()}, "speeds must be a non-empty list"),
    ({"V": 3.0}, "V and alpha_start are the study's axes"),
    ({"variants": (5,)}, "variant 5 is not allowed"),
    ({"Luz": -1.0}, "alpha_0 = -1.0 is not allowed"),
    ({"noise": 1.0}, "unknown parameter 'noise'"),
    ({"settings": None, "np": 1e-10}, "adds no measurement noise"),
])
def test_bad_requests_are_refused_before_anything_runs(kwargs, message):
    with pytest.raises(ValueError, match=message):
        phaseplane.shimmy(**{"speeds": (1.0,), "readings_speeds": (), **kwargs}, workers=0,
                          pendulum_fmu="no-such.fmu")


@pytest.mark.parametrize("field, value, message", [
    ("step", 0.0, "step = 0.0 is not allowed"), ("coupling", "newton", "coupling = 'newton'"),
    ("t_stop", 1.00001e-3 * 7, "a whole number of steps"), ("decay_ratio", 1.0, "between 0 and 1")])
def test_bad_settings_are_refused(field, value, message):
    with pytest.raises(ValueError, match=message):
        ShimmySettings(**{"step": 1e-3, field: value})
