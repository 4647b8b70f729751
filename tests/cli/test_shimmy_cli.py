"""``phaseplane shimmy`` and ``phaseplane build-ssp``: what they write, and their errors in one line."""

import json

import pyarrow.csv as pacsv
import pytest

from phaseplane import cli
from phaseplane.coupled.ssp import validate_ssp


@pytest.mark.slow
def test_shimmy_writes_its_tables_summary_and_figures(fmu_path, tyre_fmu_path, tmp_path, capsys):
    argv = ["shimmy", "--out", str(tmp_path), "--speeds", "5,40", "--variants", "3", "--amplitudes", "0.02",
            "--readings-speeds", "5", "--step", "1e-3", "--t-stop", "3", "--pendulum-fmu", str(fmu_path),
            "--tyre-fmu", str(tyre_fmu_path), "--workers", "0", "--no-progress", "--set", "T_kin=1",
            "--set", "T_stat=1"]  # dry friction well above its threshold (DF: 38 mrad at 5 m/s)
    assert cli.main(argv) == 0
    runs = pacsv.read_csv(tmp_path / "shimmy.csv").to_pylist()
    assert [(row["variant"], row["V"], row["motion"]) for row in runs] == [(3, 5.0, "rests"), (3, 40.0, "rests")]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["parameters"]["pendulum"]["M_TK0"] == 1.0 and summary["critical_speed"] == {}
    assert summary["readings"][0]["motion"] == "rests" and summary["settings"]["step"] == 1e-3
    assert (tmp_path / "readings_variant3_V5.csv").is_file()
    for stem in ("shimmy_amplitude", "shimmy_growth", "shimmy_orbit", "readings_variant3_V5"):
        assert (tmp_path / f"{stem}.png").stat().st_size > 10_000, stem
    assert "2 runs in" in capsys.readouterr().out


@pytest.mark.parametrize("argv, words", [
    (["--variants", "5"], ["variants are 1, 2, 3 or 4"]),
    (["--speeds", "-1"], ["speeds must be >= 0 m/s"]),
    (["--set", "V=3"], ["V and alpha_start are the study's axes"]),
    (["--coupling", "newton"], ["invalid choice: 'newton'"]),
    (["--step", "0"], ["step = 0.0 is not allowed"]),
    (["--set", "Luz=-1"], ["alpha_0 = -1.0 is not allowed"]),
])
def test_shimmy_errors_are_one_line(tmp_path, capsys, argv, words):
    try:
        code = cli.main(["shimmy", "--out", str(tmp_path), "--workers", "0", *argv])
    except SystemExit as done:  # argparse's own errors
        code = done.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and all(word in err for word in words), err


def test_build_ssp_writes_a_valid_ssp(fmu_path, tyre_fmu_path, tmp_path, capsys):
    assert cli.main(["build-ssp", "--dest", str(tmp_path), "--pendulum-fmu", str(fmu_path), "--tyre-fmu",
                     str(tyre_fmu_path), "--set", "V=12.5"]) == 0
    ssp = tmp_path / "SteeringShimmy.ssp"
    assert capsys.readouterr().out.strip() == str(ssp) and validate_ssp(ssp) == []
    from phaseplane.coupled.hosts import set_values
    assert set_values(ssp, 2)["tyre"]["V"] == 12.5

