"""Studies too large for memory or patience are refused before anything is allocated or run."""

import math
import time

import pytest

from phaseplane import cli
from phaseplane.studies import sweep
from phaseplane.studies.settings import MAX_RUN_STEPS, MAX_RUNS, RunSettings
from phaseplane.studies.sweep import parse_spec


@pytest.mark.parametrize("spec, message", [
    ({"grid": {"Luz": {"start": 0, "stop": 0.01, "num": 10_000}, "T_kin": {"start": 0, "stop": 0.2, "num": 10_000}}},
     rf"\[grid\] is the product of Luz 10000 x T_kin 10000: 100000000 runs, more than the {MAX_RUNS}"),
    ({"grid": {"Luz": {"start": 0, "stop": 0.01, "num": 100_000_000}}}, "grid.Luz.num = 100000000: 100000000 runs"),
    ({"random": {"n": 100_000_000, "seed": 1, "Luz": [0, 0.01]}}, "random.n = 100000000: 100000000 runs"),
    # 1e12 s at omega = 1 rad/s: ceil(1e12/(2 pi)) = 159154943092 periods, (that + 20) x 64 steps.
    ({"grid": {"Luz": [0.0]}, "run": {"t_transient": 1e12}},
     r"run\.t_transient = 1000000000000\.0 s is 159154943092 forcing periods at omega = 1\.0 rad/s: .* 1\.02e\+13 "
     rf"steps, more than the {MAX_RUN_STEPS}"),
    ({"grid": {"Luz": [0.0]}, "run": {"steps_per_period": 100_000_000}},
     r"run\.periods x run\.steps_per_period = 20 x 100000000 = 2000000000 steps per run"),
])
def test_a_study_too_large_is_refused_at_once(spec, message):
    start = time.perf_counter()
    with pytest.raises(ValueError, match=message):
        parse_spec(spec, "guid")
    assert time.perf_counter() - start < 5.0  # refused up front, not after building 1e8 runs


def test_force_lifts_the_number_of_runs_but_not_the_size_of_a_run(monkeypatch):
    monkeypatch.setattr(sweep, "MAX_RUNS", 3)
    grid = {"grid": {"Luz": [0.0, 0.005], "T_kin": [0.1, 0.2]}}
    with pytest.raises(ValueError, match="4 runs, more than the 3 a sweep runs unless forced"):
        parse_spec(grid, "guid")
    assert len(parse_spec(grid, "guid", force=True).runs) == 4
    with pytest.raises(ValueError, match="shorten t_transient"):
        parse_spec({**grid, "run": {"t_transient": 1e12}}, "guid", force=True)


def test_run_settings_bound_the_steps_of_one_run():
    # Omega = 2 pi rad/s: one period per second; (transient periods + 20) x 64 steps.
    largest = MAX_RUN_STEPS // 64 - 20
    assert RunSettings(t_transient=largest).timing(2 * math.pi)[0] == largest
    with pytest.raises(ValueError, match="shorten t_transient"):
        RunSettings(t_transient=largest + 1).timing(2 * math.pi)


def test_the_command_refuses_a_huge_grid_in_one_line_and_runs_it_with_force(fmu_path, tmp_path, capsys,
                                                                            monkeypatch):
    spec = tmp_path / "huge.toml"
    spec.write_text("[grid]\nLuz = {start = 0.0, stop = 0.01, num = 10000}\nT_kin = {start = 0.0, stop = 0.2, "
                    "num = 10000}\n")
    argv = ["sweep", str(spec), "--out", str(tmp_path / "out"), "--fmu", str(fmu_path), "--workers", "0"]
    assert cli.main(argv) == 2
    error = capsys.readouterr().err
    assert error.startswith("phaseplane: error: ") and error.count("\n") == 1 and "--force" in error
    monkeypatch.setattr(sweep, "MAX_RUNS", 1)
    spec.write_text("[grid]\nOmega = [3.0, 9.0]\n[run]\nt_transient = 1.0\nperiods = 2\nsteps_per_period = 32\n")
    assert cli.main([*argv, "--no-progress"]) == 2
    assert "2 runs, more than the 1" in capsys.readouterr().err
    assert cli.main([*argv, "--no-progress", "--force"]) == 0
    assert "2 runs done" in capsys.readouterr().out
