"""The phaseplane commands run, analyze (and paper's argument checks) in-process, and one real console run."""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from phaseplane.analysis.readings import analyze
from phaseplane.cli import main
from phaseplane.records import write_record


@pytest.fixture
def record_csv(tmp_path):
    """A linear steady response B sin(t - lag) to sin(t) over 30 periods, sampled 64 times a period."""
    t = np.arange(30 * 64 + 1) * (2 * math.pi / 64)
    path = tmp_path / "rec.csv"
    write_record(path, {"t": t, "M": np.sin(t), "alpha": 0.01 * np.sin(t - 0.2)})
    return path


def one_line_error(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("phaseplane: error:"), err
    for word in words:
        assert word in err, err


def test_analyze_json_keys_and_values(record_csv, capsys):
    assert main(["analyze", str(record_csv), "--time-column", "t", "--input-column", "M",
                 "--output-column", "alpha", "--omega", "1", "--json"]) == 0
    readings = json.loads(capsys.readouterr().out)
    t = np.arange(30 * 64 + 1) * (2 * math.pi / 64)
    assert readings.keys() == analyze(t, np.sin(t), 0.01 * np.sin(t - 0.2), 1.0).keys()
    assert readings["first_harmonic"]["amplitude"] == pytest.approx(0.01, rel=1e-9)
    assert readings["first_harmonic"]["phase"] == pytest.approx(0.2, rel=1e-9)
    assert readings["poincare"]["classification"] == "period-1"
    # the 64-gon inscribed in the ellipse: pi A B sin(lag) * 64 sin(2 pi/64) / (2 pi)
    area = math.pi * 0.01 * math.sin(0.2) * 64 * math.sin(2 * math.pi / 64) / (2 * math.pi)
    assert readings["loop_area"] == pytest.approx(area, rel=1e-9)


def test_analyze_text(record_csv, capsys):
    assert main(["analyze", str(record_csv), "--time-column", "t", "--input-column", "M", "--omega", "1"]) == 0
    assert "period-1" in capsys.readouterr().out


def test_run_forced_with_noise_and_free(fmu_path, tmp_path, capsys):
    assert main(["run", "Luz=0", "T_kin=0", "T_stat=0", "np=5e-10", "--fmu", str(fmu_path), "--out", str(tmp_path),
                 "--t-stop", "14", "--t-transient", "1", "--step", "0.01", "--name", "forced"]) == 0
    result = json.loads((tmp_path / "forced.json").read_text())
    assert result["noise_sigma"] == pytest.approx(math.sqrt(5e-10 / 0.01))
    assert result["parameters"]["alpha_0"] == 0.0
    assert main(["run", "--free", "--fmu", str(fmu_path), "--out", str(tmp_path), "--t-stop", "3",
                 "--name", "free"]) == 0
    rest = json.loads((tmp_path / "free.json").read_text())["rest"]
    assert rest["stuck_end"] and abs(rest["alpha_end"]) <= 0.01 + 0.2 / 100
    for stem in ("forced", "free"):
        for suffix in (".csv", ".png", ".svg"):
            assert (tmp_path / (stem + suffix)).is_file()


def test_run_with_measured_moment(fmu_path, tmp_path):
    t = np.linspace(0.0, 2.0, 201)
    write_record(tmp_path / "m.csv", {"time": t, "M": 0.5 * np.ones_like(t)})
    assert main(["run", "Ampl=0", "Luz=0", "T_kin=0", "T_stat=0", "--m-ext-csv", str(tmp_path / "m.csv"),
                 "--fmu", str(fmu_path), "--out", str(tmp_path), "--step", "0.01"]) == 0
    final = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)[-1]
    assert final[1] == 0.5  # M_w is the measured moment


def test_bad_inputs(fmu_path, record_csv, tmp_path, capsys):
    fmu = ["--fmu", str(fmu_path)]
    one_line_error(capsys, ["run", "Kx=1", *fmu], "unknown parameter 'Kx'")
    one_line_error(capsys, ["run", "np=-5e-10", *fmu], "noise power np must be >= 0")
    one_line_error(capsys, ["run", "--fmu", str(tmp_path / "none.fmu")], "FMU not found", "none.fmu")
    one_line_error(capsys, ["paper", "--out", str(tmp_path), "--fmu", str(tmp_path / "none.fmu")], "FMU not found")
    one_line_error(capsys, ["analyze", str(record_csv), "--omega", "1"], "no column 'time'", "'t', 'M', 'alpha'")
    bad = tmp_path / "bad.csv"
    bad.write_text('"time","M_w","alpha"\n0,0,0\n1,1,1\n0.5,0,0\n2,1,1\n')
    one_line_error(capsys, ["analyze", str(bad), "--omega", "1"], "not strictly increasing at data row 3")
    one_line_error(capsys, ["analyze", str(tmp_path / "missing.csv"), "--omega", "1"], "missing.csv")


def test_console_script_reports_one_line(record_csv):
    script = shutil.which("phaseplane", path=str(Path(sys.executable).parent))
    assert script, "the phaseplane console script is not installed"
    done = subprocess.run([script, "analyze", str(record_csv), "--omega", "1", "--output-column", "angle"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "no column 'time', 'M_w', 'angle'" in done.stderr
