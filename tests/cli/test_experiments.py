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
    """The command fails with exit code 2 and one line on stderr (argparse's own errors exit from parse_args)."""
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    assert code == 2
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
    one_line_error(capsys, ["run", "np=-5e-10", *fmu], "noise power np = -5e-10 is not allowed: it must be a finite number >= 0")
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


def test_analyze_finds_omega_transient_and_noise_in_the_record(tmp_path, capsys):
    # the period-2 response, sampled every 0.0137 s from t = 500 s, forced at 2 rad/s (not given)
    t = 500.0 + np.arange(0.0, 60 * math.pi, 0.0137)
    alpha = 0.01 * np.sin(2 * t) + 0.004 * np.sin(t + 0.3)
    write_record(tmp_path / "p2.csv", {"time": t, "M_w": np.sin(2 * t + 0.4), "alpha": alpha})
    assert main(["analyze", str(tmp_path / "p2.csv"), "--json"]) == 0
    readings = json.loads(capsys.readouterr().out)
    assert readings["omega"] == pytest.approx(2.0, rel=1e-9)
    assert t[0] <= readings["t_transient"] < t[0] + math.pi
    assert readings["poincare"]["classification"] == "period-2"
    # read at multiples of omega/2: the sub-harmonic is the first component, the forcing's the second
    amplitude = readings["harmonics"]["amplitude"]
    assert amplitude[0] == pytest.approx(0.004, rel=1e-3) and amplitude[1] == pytest.approx(0.01, rel=1e-3)
    assert readings["first_harmonic"]["amplitude"] == pytest.approx(0.01, rel=1e-3)
    assert readings["thd"] == pytest.approx(0.4, rel=1e-2)
    assert main(["analyze", str(tmp_path / "p2.csv")]) == 0
    text = capsys.readouterr().out
    assert "2 rad/s" in text and "from the input" in text and "period-2" in text


def test_analyze_warns_of_an_omega_the_input_contradicts(record_csv, capsys):
    argv = ["analyze", str(record_csv), "--time-column", "t", "--input-column", "M", "--omega", "1.01", "--json"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "warning: omega = 1.01 rad/s was given" in captured.err
    assert json.loads(captured.out)["omega"] == 1.01


def test_analyze_and_run_errors_are_one_line(fmu_path, record_csv, tmp_path, capsys):
    t = np.arange(0.0, 50.0, 0.01)
    write_record(tmp_path / "flat.csv", {"time": t, "M_w": np.zeros_like(t), "alpha": np.sin(t)})
    one_line_error(capsys, ["analyze", str(tmp_path / "flat.csv")], "omega not given", "constant")
    one_line_error(capsys, ["analyze", str(record_csv), "--time-column", "t", "--input-column", "M", "--noise-sigma",
                            "-1"], "noise_sigma = -1.0 is not allowed")
    one_line_error(capsys, ["analyze", str(record_csv), "--omega", "abc"], "invalid float value: 'abc'")
    fmu = ["--fmu", str(fmu_path), "--out", str(tmp_path)]
    one_line_error(capsys, ["run", "--step", "0", *fmu], "--step = 0.0 is not allowed: it must be a finite number > 0")
    one_line_error(capsys, ["run", "--t-stop", "0", *fmu], "--t-stop = 0.0 is not allowed: it must be a finite number > 0")
    one_line_error(capsys, ["run", "--t-stop", "nan", *fmu], "--t-stop")
    one_line_error(capsys, ["run", "--name", "../../x", *fmu], "--name must be a plain file name")
    one_line_error(capsys, ["run", "--t-transient", "20", "--t-stop", "10", *fmu], "not before the stop time")
    one_line_error(capsys, ["run", "--bogus", *fmu], "unrecognized arguments: --bogus")
    one_line_error(capsys, ["paper", "--workers", "x", "--out", str(tmp_path)], "invalid int value")
    assert not (tmp_path.parent / "x.csv").exists()


def test_run_of_a_wheel_that_never_breaks_away_reads_so(fmu_path, tmp_path, capsys):
    # static friction 5 N.m against a moment of 1 N.m: the wheel never moves (a legal experiment)
    assert main(["run", "T_stat=5", "T_kin=5", "--fmu", str(fmu_path), "--out", str(tmp_path)]) == 0
    readings = json.loads((tmp_path / "run.json").read_text())["readings"]
    assert readings["poincare"]["classification"] == "undetermined"
    assert readings["poincare"]["reason"].startswith("the wheel does not move")
    assert readings["thd"] is None and readings["first_harmonic"]["amplitude"] == 0.0
    assert main(["analyze", str(tmp_path / "run.csv")]) == 0
    out = capsys.readouterr().out
    assert "undetermined (the wheel does not move)" in out and "THD               n/a (no motion)" in out


@pytest.mark.parametrize("damage, words", [
    (lambda r: {name: x[:3] for name, x in r.items()}, ["the record has 3 samples; a reading needs at least 20"]),
    (lambda r: dict(r, time=r["time"] * 1e-300), ["the typical time step is", "below 1e-09 s"]),
    (lambda r: dict(r, time=1e300 * (1 + r["time"] * 1e-6)), ["the record spans", "more than 1e+09 s"]),
    (lambda r: dict(r, alpha=np.where(np.arange(r["time"].size) % 3 == 0, 9.0, r["alpha"])), ["mostly damage"]),
])
def test_analyze_refuses_degenerate_records_in_one_line(tmp_path, capsys, damage, words):
    t = np.arange(0.0, 60.0, 0.01)
    write_record(tmp_path / "bad.csv", damage({"time": t, "M_w": np.sin(t), "alpha": 0.01 * np.sin(t - 0.2)}))
    one_line_error(capsys, ["analyze", str(tmp_path / "bad.csv")], *words)


def test_analyze_warns_of_what_it_left_out(tmp_path, capsys):
    t = np.arange(0.0, 60.0, 0.01)
    alpha = 0.01 * np.sin(t - 0.2)
    alpha[1000] = 1e308
    keep = (t < 30.0) | (t > 32.0)
    write_record(tmp_path / "rec.csv", {"time": t[keep], "M_w": np.sin(t[keep]), "alpha": alpha[keep]})
    assert main(["analyze", str(tmp_path / "rec.csv")]) == 0
    captured = capsys.readouterr()
    assert "phaseplane analyze: warning: alpha: 1 outlier left out (t = 10 s)" in captured.err
    assert "phaseplane analyze: warning: 1 gap in the time stamps (2.02 s after t = 29.99 s)" in captured.err
    assert "gap               2.02 s after t = 29.99 s" in captured.out and "period-1" in captured.out


def test_run_table_1_defaults_read_period_1_and_record_what_was_run(fmu_path, tmp_path):
    assert main(["run", "M_ext=0.05", "--fmu", str(fmu_path), "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "run.json").read_text())
    assert result["readings"]["poincare"]["classification"] == "period-1"
    assert result["inputs"]["M_ext"] == 0.05  # applied and recorded
    T = 2 * math.pi  # Table 1: omega = 1 rad/s
    assert result["run"]["step"] == pytest.approx(T / 256)
    assert result["run"]["t_stop"] == pytest.approx(110 * T)
    assert result["readings"]["omega"] == 1.0
    # the default step divides the period: a sample at every stroboscopic instant
    t = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1, usecols=0)
    assert np.allclose(t[::256], T * np.arange(111), rtol=0, atol=1e-9)


def test_run_with_a_periodic_measured_moment_reads_it_forced(fmu_path, tmp_path):
    t = np.linspace(0.0, 60.0, 6001)
    write_record(tmp_path / "m.csv", {"time": t, "M": np.sin(1.5 * t)})
    assert main(["run", "Ampl=0", "Luz=0", "T_kin=0", "T_stat=0", "--m-ext-csv", str(tmp_path / "m.csv"),
                 "--fmu", str(fmu_path), "--out", str(tmp_path), "--step", "0.01"]) == 0
    result = json.loads((tmp_path / "run.json").read_text())
    assert result["readings"]["omega"] == pytest.approx(1.5, rel=1e-4)  # estimated from the input
    assert result["inputs"]["m_ext_csv"] == {"file": str(tmp_path / "m.csv"), "columns": ["time", "M"]}


def test_run_titles_say_what_was_run():
    from argparse import Namespace

    from phaseplane.cli.experiments import _run_title
    from phaseplane.model.parameters import DEFAULTS

    args = Namespace(free=False, m_ext_sine=None, m_ext_csv="rec/m.csv", name="run")
    title = _run_title(args, dict(DEFAULTS, M_w0=0.0), 0.0)
    assert "M_ext measured, from m.csv" in title and "free" not in title
    assert "M_w = 1 sin(1 t) N.m" in _run_title(Namespace(free=False, m_ext_sine=None, m_ext_csv=None, name="r"),
                                                    dict(DEFAULTS), 0.0)
    assert "free vibration from alpha = 0.05 rad" in _run_title(
        Namespace(free=True, m_ext_sine=None, m_ext_csv=None, name="r"), dict(DEFAULTS, alpha_start=0.05), 0.0)
