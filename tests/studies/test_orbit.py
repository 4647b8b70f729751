"""Orbit diagram: continuation through tunable parameters; variant 1 gives its closed-form map point."""

import math

import pytest

from phaseplane import cli
from phaseplane.studies.cluster import dask_client
from phaseplane.studies.orbit import orbit_diagram
from phaseplane.studies.settings import RunSettings

VARIANT_1 = {"Luz": 0.0, "T_kin": 0.0, "T_stat": 0.0, "phi": 0.3}
J, MU, K = 0.5, 0.5, 100.0
SETTINGS = RunSettings(t_transient=40.0, periods=3, steps_per_period=32)


def steady_alpha(omega, M_w0, strobe_phase):
    """alpha of the linear steady state where the forcing phase omega*t + phi is strobe_phase."""
    omega_0, xi = math.sqrt(K / J), 0.5 * MU / math.sqrt(J * K)
    r = omega / omega_0
    B = M_w0 / K / math.hypot(1.0 - r * r, 2.0 * xi * r)
    return B * math.sin(strobe_phase - math.atan2(2.0 * xi * r, 1.0 - r * r)), B


@pytest.fixture(scope="module")
def client():
    with dask_client(n_workers=2) as client:
        yield client


def _check_variant_1(rows, omega_of, M_w0_of, strobe_phase):
    for row in rows.to_pylist():
        alpha, B = steady_alpha(omega_of(row["value"]), M_w0_of(row["value"]), strobe_phase)
        assert row["alpha"] == pytest.approx(alpha, abs=1e-6 * B)
        assert row["classification"] == "period-1"


def test_variant_1_omega_both_ways_on_dask(fmu_path, client):
    omegas = [4.0, 12.0, 15.0, 25.0]
    rows = orbit_diagram("Omega", omegas, fmu=fmu_path, settings=SETTINGS, direction="both", strobe_phase=0.7,
                         client=client, **VARIANT_1)
    assert rows.num_rows == 2 * 4 * 3
    assert [row["value"] for row in rows.to_pylist() if row["index"] == 1] == omegas + omegas[::-1]
    # One point per value: every map point of a value is the same closed-form one.
    _check_variant_1(rows, lambda v: v, lambda v: 1.0, 0.7)


def test_variant_1_amplitude_serial(fmu_path):
    rows = orbit_diagram("M_w0", [0.5, 1.0, 3.0], fmu=fmu_path, settings=SETTINGS, direction="up",
                         strobe_phase=-1.2, workers=0, **dict(VARIANT_1, Omega=10.0))
    _check_variant_1(rows, lambda v: 10.0, lambda v: v, -1.2)


def test_freeplay_and_friction_command(fmu_path, tmp_path, capsys):
    out = tmp_path / "orbit"
    argv = ["orbit", "--out", str(out), "--parameter", "Ampl", "--start", "0.3", "--stop", "1.5", "--num", "3",
            "--direction", "up", "--t-transient", "5", "--periods", "4", "--fmu", str(fmu_path), "--workers", "0",
            "--no-progress"]
    assert cli.main(argv) == 0
    lines = (out / "orbit.csv").read_text().splitlines()
    assert lines[0].split(",")[:2] == ['"branch"', '"Ampl"'] and len(lines) == 1 + 3 * 4
    assert (out / "orbit.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("name, message", [("K", "steps a tunable parameter"), ("Lux", "unknown parameter")])
def test_fixed_or_unknown_parameter_is_refused(fmu_path, name, message):
    with pytest.raises(ValueError, match=message):
        orbit_diagram(name, [1.0], fmu=fmu_path, workers=0)
