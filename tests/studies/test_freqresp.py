"""Frequency response: variant 1 is the transfer function of eq. (17), on the Dask path."""

import json
import math

import pytest

from phaseplane import cli
from phaseplane.studies.cluster import dask_client
from phaseplane.studies.freqresp import frequency_response
from phaseplane.studies.settings import RunSettings

VARIANT_1 = {"Luz": 0.0, "T_kin": 0.0, "T_stat": 0.0}
J, MU, K = 0.5, 0.5, 100.0  # Table 1
# Below, near and above omega_0 = 14.14 rad/s.
OMEGAS = [1.0, 7.0, 13.0, 14.142, 16.0, 40.0]
# 40 s of transient: Table 1's free motion decays as exp(-mu t / (2 J)) = exp(-20).
SETTINGS = RunSettings(t_transient=40.0, periods=4, steps_per_period=32)


def closed_form(omega, M_w0):
    """B1 and lag of J a'' + mu a' + k a = M_w0 sin(omega t) in steady state (fmu_src/README.md, Known answers)."""
    omega_0, xi = math.sqrt(K / J), 0.5 * MU / math.sqrt(J * K)
    r = omega / omega_0
    return M_w0 / K / math.hypot(1.0 - r * r, 2.0 * xi * r), math.atan2(2.0 * xi * r, 1.0 - r * r)


@pytest.fixture(scope="module")
def client():
    with dask_client(n_workers=2) as client:
        yield client


def test_variant_1_is_G_of_eq_17(fmu_path, client):
    table = frequency_response(OMEGAS, [0.5, 2.0], fmu=fmu_path, settings=SETTINGS, client=client, **VARIANT_1)
    assert table.num_rows == 12
    for row in table.to_pylist():
        B1, lag = closed_form(row["omega"], row["M_w0"])
        assert row["amplitude"] == pytest.approx(B1, rel=1e-6)
        assert row["phase"] == pytest.approx(lag, rel=1e-6)
        # The overlay is the same closed form.
        assert row["linear_gain"] == pytest.approx(B1 / row["M_w0"], rel=1e-12)
        assert row["linear_phase"] == pytest.approx(lag, rel=1e-12)


def test_command_writes_csv_json_and_plot(fmu_path, tmp_path):
    out = tmp_path / "fr"
    argv = ["freqresp", "--out", str(out), "--omega", "5,15", "--amplitudes", "1", "--t-transient", "2",
            "--periods", "3", "--steps-per-period", "32", "--fmu", str(fmu_path), "--workers", "0", "--no-progress",
            "--set", "Luz=0.005"]
    assert cli.main(argv) == 0
    data = json.loads((out / "freqresp.json").read_text())
    assert data["parameters"]["alpha_0"] == 0.005 and len(data["rows"]) == 2
    assert data["linear"]["omega_0"] == pytest.approx(math.sqrt(200.0))
    assert len((out / "freqresp.csv").read_text().splitlines()) == 3
    assert (out / "freqresp.png").read_bytes()[:4] == b"\x89PNG"


def test_swept_name_in_set_is_refused(fmu_path, tmp_path, capsys):
    argv = ["freqresp", "--out", str(tmp_path), "--omega", "5", "--fmu", str(fmu_path), "--workers", "0",
            "--set", "Omega=3"]
    assert cli.main(argv) == 2
    assert "M_w0 and omega are the axes of the frequency response" in capsys.readouterr().err
