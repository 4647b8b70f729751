"""Sweeps: the same numbers on a 2-worker LocalCluster as serially, resuming repeats no run, clear spec errors."""

import dataclasses
import math

import pyarrow.parquet as pq
import pytest

from phaseplane import cli
from phaseplane.studies import sweep
from phaseplane.studies.cluster import dask_client
from phaseplane.studies.runs import fmu_guid
from phaseplane.studies.sweep import ResultStore, parse_spec, run_sweep

# Short runs: the point is the machinery, not settled physics.
SPEC = {
    "fixed": {"Ampl": 1.0, "K": 100.0},
    "grid": {"Luz": [0.0, 0.01], "Omega": [3.0, 9.0], "sigma": [0.0, 1e-4]},
    "run": {"t_transient": 2.0, "periods": 4, "steps_per_period": 32},
}


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of two worker processes (loopback, no dashboard) for this module."""
    with dask_client(n_workers=2) as client:
        yield client


@pytest.fixture(scope="module")
def guid(fmu_path):
    return fmu_guid(fmu_path)


def _rows(store):
    return {row["key"]: row for row in store.read().to_pylist()}


def _same(a, b):
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def test_cluster_gives_the_serial_numbers(fmu_path, guid, client, tmp_path):
    spec = parse_spec(SPEC, guid)
    serial, parallel = ResultStore(tmp_path / "serial", spec.varied), ResultStore(tmp_path / "dask", spec.varied)
    run_sweep(spec, fmu_path, serial)
    summary = run_sweep(spec, fmu_path, parallel, client)
    assert summary == {"executed": 8, "skipped": 0, "failed": 0}
    expected, got = _rows(serial), _rows(parallel)
    assert expected.keys() == got.keys() and len(got) == 8
    for key, row in expected.items():
        assert all(_same(value, got[key][name]) for name, value in row.items()), key
    # The readings are those of a forced response: a first harmonic and a dissipating loop.
    assert all(row["amplitude"] > 0 and row["loop_area"] > 0 and 0 <= row["stick_fraction"] <= 1
               for row in got.values())
    # Noise is seeded per run: the noisy runs differ from the clean ones, reproducibly.
    assert len({row["max_abs_alpha"] for row in got.values()}) == 8


def test_resume_after_interruption_repeats_no_run(fmu_path, guid, tmp_path, monkeypatch):
    spec = parse_spec(SPEC, guid)
    executed, limit = [], [3]
    real_task = sweep.run_task

    def counted(run, fmu_path):
        if len(executed) == limit[0]:
            raise KeyboardInterrupt  # as Ctrl-C would, between two runs
        executed.append(run.key)
        return real_task(run, fmu_path)

    monkeypatch.setattr(sweep, "run_task", counted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied), flush_every=100)
    # What finished before the interruption is on disk, in Parquet and CSV.
    assert len(_rows(ResultStore(tmp_path, spec.varied))) == 3
    limit[0] = math.inf
    store = ResultStore(tmp_path, spec.varied)
    assert run_sweep(spec, fmu_path, store) == {"executed": 5, "skipped": 3, "failed": 0}
    assert sorted(executed) == sorted(run.key for run in spec.runs)  # each run once
    assert sorted(_rows(store)) == sorted(executed)
    assert len((tmp_path / "results.csv").read_text().splitlines()) == 1 + 8
    # A third start has nothing left to do.
    assert run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied))["executed"] == 0


def test_subset_then_full_set(fmu_path, guid, tmp_path):
    spec = parse_spec(SPEC, guid)
    run_sweep(dataclasses.replace(spec, runs=spec.runs[:2]), fmu_path, ResultStore(tmp_path, spec.varied))
    summary = run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied))
    assert summary["executed"] == 6 and summary["skipped"] == 2
    table = pq.read_table(tmp_path / "parts")
    assert sorted(table.column("key").to_pylist()) == sorted(run.key for run in spec.runs)


def test_random_sample_is_seeded(guid):
    spec = {"random": {"n": 5, "seed": 3, "Luz": [0.0, 0.02], "Omega": {"low": 1.0, "high": 30.0, "log": True}}}
    first, again = parse_spec(spec, guid), parse_spec(spec, guid)
    other = parse_spec({"random": dict(spec["random"], seed=4)}, guid)
    assert [r.key for r in first.runs] == [r.key for r in again.runs]
    assert {r.key for r in first.runs}.isdisjoint(r.key for r in other.runs)
    assert all(1.0 <= r.parameters["omega"] <= 30.0 and 0 <= r.parameters["alpha_0"] <= 0.02 for r in first.runs)


@pytest.mark.parametrize("spec, message", [
    ({"grid": {"Luz": [0.0]}, "runs": {}}, "unknown key 'runs' in top level"),
    ({"fixed": {"K": 1.0}}, "exactly one of the tables"),
    ({"grid": {"Lux": [0.0]}}, r"grid.Lux: unknown parameter 'Lux'; allowed: .*Luz"),
    ({"grid": {"Luz": []}}, "grid.Luz is an empty list"),
    ({"grid": {"Luz": [0.0, "a"]}}, r"grid.Luz\[1\] = 'a' is not allowed: it must be a finite number"),
    ({"grid": {"Luz": {"start": 0.0, "num": 3}}}, "grid.Luz needs stop"),
    ({"grid": {"Luz": [-0.01]}}, "alpha_0 = -0.01 is not allowed"),
    ({"grid": {"Luz": [0.0]}, "fixed": {"Luz": 0.0}}, "Luz both fixed and swept"),
    ({"grid": {"Luz": [0.0], "alpha_0": [0.0]}}, "given twice"),
    ({"grid": {"Omega": [0.0]}}, r"omega \(Omega\) = 0.0 is not allowed"),
    ({"grid": {"Luz": [0.0]}, "run": {"period": 3}}, "unknown key 'period' in \\[run\\]; allowed: t_transient"),
    ({"grid": {"Luz": [0.0]}, "run": {"steps_per_period": 8}}, "run.steps_per_period = 8 is not allowed"),
    ({"random": {"n": 3, "Luz": [0, 1]}}, "random.seed = None is not allowed"),
    ({"random": {"n": 3, "seed": 1, "Luz": [1, 0]}}, "random.Luz = \\[1.0, 0.0\\] is not allowed"),
    ({"grid": {"Luz": [0.0], "K": [1.0]}, "heatmap": [{"reading": "amp", "x": "Luz", "y": "K"}]},
     "heatmap\\[0\\].reading = 'amp' is not allowed: it must be one of amplitude"),
    ({"grid": {"Luz": [0.0], "K": [1.0]}, "heatmap": [{"reading": "thd", "x": "Luz", "y": "J"}]},
     "heatmap\\[0\\].y = 'J' is not allowed: it must be a swept name"),
])
def test_bad_spec_is_named(spec, message):
    with pytest.raises(ValueError, match=message):
        parse_spec(spec, "guid")


def test_bad_spec_file_on_the_command_line(fmu_path, tmp_path, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text("[grid]\nLuz = [0.0, 0.01]\nT_kinn = [0.1]\n")
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--fmu", str(fmu_path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("phaseplane: error: ") and "bad.toml: grid.T_kinn: unknown parameter" in error
    assert len(error.splitlines()) == 1


def test_command_on_a_running_scheduler_then_serial(fmu_path, client, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text("[grid]\nLuz = [0.0, 0.01]\nT_kin = [0.0, 0.2]\n"
                    "[run]\nt_transient = 1.0\nperiods = 3\nsteps_per_period = 32\n")
    out = tmp_path / "out"
    argv = ["sweep", str(spec), "--out", str(out), "--fmu", str(fmu_path), "--no-progress"]
    assert cli.main([*argv, "--scheduler", client.scheduler.address]) == 0
    assert "4 runs done, 0 already" in capsys.readouterr().out
    assert (out / "heatmap_amplitude_Luz_T_kin.png").read_bytes()[:4] == b"\x89PNG"
    assert len((out / "results.csv").read_text().splitlines()) == 5
    assert cli.main([*argv, "--workers", "0"]) == 0
    assert "0 runs done, 4 already" in capsys.readouterr().out


def test_api_returns_the_table_of_the_store(fmu_path, guid, tmp_path):
    import phaseplane as pp

    small = dict(SPEC, grid={"Luz": [0.0, 0.01], "Omega": [3.0]})
    table = pp.sweep(small, fmu=fmu_path, workers=0)  # a temporary store
    store = ResultStore(tmp_path, parse_spec(small, guid).varied)
    run_sweep(parse_spec(small, guid), fmu_path, store)
    assert _rows_sorted(table) == _rows_sorted(store.read())


def _rows_sorted(table):
    return sorted(table.to_pylist(), key=lambda row: row["key"])
