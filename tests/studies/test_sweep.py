"""Sweeps: the same numbers on a 2-worker LocalCluster as serially, resuming repeats no run, a damaged or
shared result directory loses nothing, failed runs are recorded and retried, clear spec errors.

The same on a cluster of separate processes, with workers and clients killed: test_cluster.py.
"""

import dataclasses
import math
import os

import pyarrow.parquet as pq
import pytest
from store_checks import same, stored_rows

from phaseplane import cli
from phaseplane.model.karnopp import MAX_STEPS
from phaseplane.studies import sweep
from phaseplane.studies.cluster import dask_client
from phaseplane.studies.runners import fmu_guid
from phaseplane.studies.runs import execute, failed_readings
from phaseplane.studies.sweep import ResultStore, StoreInUse, parse_spec, run_sweep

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


@pytest.fixture(scope="module")
def serial(fmu_path, guid, tmp_path_factory):
    """The result directory of SPEC run serially, in one go: what every other way of running it must give."""
    spec = parse_spec(SPEC, guid)
    out = tmp_path_factory.mktemp("serial")
    assert run_sweep(spec, fmu_path, ResultStore(out, spec.varied)) == {"executed": 8, "skipped": 0, "failed": 0}
    return out


def _same_rows(got, expected):
    assert got.keys() == expected.keys()
    for key, row in expected.items():
        assert all(same(value, got[key][name]) for name, value in row.items()), key


def test_cluster_gives_the_serial_numbers(fmu_path, guid, client, serial, tmp_path):
    spec = parse_spec(SPEC, guid)
    summary = run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied), client)
    assert summary == {"executed": 8, "skipped": 0, "failed": 0}
    got = stored_rows(tmp_path)
    _same_rows(got, stored_rows(serial))
    # The same results file, byte for byte, however the runs were spread and whatever order they finished in.
    assert (tmp_path / "results.csv").read_bytes() == (serial / "results.csv").read_bytes()
    # The readings are those of a forced response: a first harmonic and a dissipating loop.
    assert all(row["amplitude"] > 0 and row["loop_area"] > 0 and 0 <= row["stick_fraction"] <= 1
               for row in got.values())
    # Noise is seeded per run: the noisy runs differ from the clean ones, reproducibly.
    assert len({row["max_abs_alpha"] for row in got.values()}) == 8


def test_resume_after_interruption_repeats_no_run(fmu_path, guid, tmp_path, monkeypatch):
    spec = parse_spec(SPEC, guid)
    executed, limit = [], [3]
    real_task = sweep.run_task

    def counted(run, fmu):
        if len(executed) == limit[0]:
            raise KeyboardInterrupt  # as Ctrl-C would, between two runs
        executed.append(run.key)
        return real_task(run, fmu)

    monkeypatch.setattr(sweep, "run_task", counted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied), flush_every=100)
    # What finished before the interruption is on disk, in Parquet and CSV.
    assert len(stored_rows(tmp_path)) == 3
    limit[0] = math.inf
    store = ResultStore(tmp_path, spec.varied)
    assert run_sweep(spec, fmu_path, store) == {"executed": 5, "skipped": 3, "failed": 0}
    assert sorted(executed) == sorted(run.key for run in spec.runs)  # each run once
    assert sorted(stored_rows(tmp_path)) == sorted(executed)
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
    assert table.to_pylist() == store.read().to_pylist()
    assert table.column("Luz").to_pylist() == [0.0, 0.01]  # in the order of the swept values


# --- the result directory: damaged, shared, and runs that fail --------------------------------------


def _parts(out):
    return sorted((out / "parts").glob("part-*.parquet"))


def test_a_deleted_part_is_run_again_and_no_part_is_overwritten(fmu_path, guid, serial, tmp_path):
    """The user deletes a part (one they think corrupt): the next sweep must redo its runs in a part of its own."""
    spec = parse_spec(SPEC, guid)
    run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied), flush_every=1)
    parts = _parts(tmp_path)
    assert len(parts) == 8
    parts.pop(2).unlink()
    kept = {path: path.read_bytes() for path in parts}
    assert run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied)) == {"executed": 1, "skipped": 7,
                                                                           "failed": 0}
    assert all(path.read_bytes() == data for path, data in kept.items())
    assert len(_parts(tmp_path)) == 8
    _same_rows(stored_rows(tmp_path), stored_rows(serial))


def test_a_part_cut_mid_write_is_set_aside_and_its_runs_redone(fmu_path, guid, serial, tmp_path):
    spec = parse_spec(SPEC, guid)
    run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied), flush_every=3)  # parts of 3, 3 and 2 runs
    cut = _parts(tmp_path)[1]
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])
    # What a writer killed before its rename leaves: a hidden file, never a result.
    (tmp_path / "parts" / f".{cut.name}.partial").write_bytes(b"PAR1 half a part")
    store = ResultStore(tmp_path, spec.varied)
    assert store.read().num_rows == 5  # the cut part is not read as a result
    assert run_sweep(spec, fmu_path, store) == {"executed": 3, "skipped": 5, "failed": 0}
    assert store.set_aside == [tmp_path / "corrupt" / cut.name] and (tmp_path / "corrupt" / cut.name).is_file()
    assert not list((tmp_path / "parts").glob(".*"))
    _same_rows(stored_rows(tmp_path), stored_rows(serial))


def test_a_second_sweep_on_the_same_out_is_refused(fmu_path, guid, tmp_path, capsys):
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text('[grid]\nLuz = [0.0, 0.01]\n[run]\nt_transient = 1.0\nperiods = 3\nsteps_per_period = 32\n')
    out = tmp_path / "out"
    argv = ["sweep", str(spec_file), "--out", str(out), "--fmu", str(fmu_path), "--workers", "0", "--no-progress"]
    spec = sweep.load_spec(spec_file, guid)
    with ResultStore(out, spec.varied).writing():  # a sweep of this process's, writing
        assert cli.main(argv) == 2
        error = capsys.readouterr().err
        assert len(error.splitlines()) == 1 and error.startswith(f"phaseplane: error: {out} is being written by "
                                                                 f"another sweep (pid {os.getpid()} on ")
        with pytest.raises(StoreInUse, match="wait for it to finish, or give another --out"):
            run_sweep(spec, fmu_path, ResultStore(out, spec.varied))
        assert not _parts(out)
    assert cli.main(argv) == 0  # once the first is done
    assert "2 runs done, 0 already" in capsys.readouterr().out


# Table 1 on the Karnopp solver: with h_karnopp = 1e-9 s one communication step (T/32 = 22 ms at
# omega = 9 rad/s) would need more than the solver's 1e7 internal steps, and the FMU refuses it (discard).
REFUSED = {
    "fixed": {"Ampl": 1.0, "solver": 1, "Omega": 9.0},
    "grid": {"h_karnopp": [1e-3, 1e-9, 5e-4]},
    "run": {"t_transient": 1.0, "periods": 3, "steps_per_period": 32},
}


def _write_spec(path, spec):
    path.write_text("".join(f"[{table}]\n" + "".join(f"{name} = {value!r}\n" for name, value in values.items())
                            for table, values in spec.items()))
    return path


def test_a_refused_step_is_recorded_and_the_rest_go_on(fmu_path, guid, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["sweep", str(_write_spec(tmp_path / "spec.toml", REFUSED)), "--out", str(out), "--fmu", str(fmu_path),
            "--workers", "0", "--no-progress"]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "3 runs done, 0 already" in printed and "1 failed" in printed and "--retry-failed" in printed
    rows = {row["h_karnopp"]: row for row in stored_rows(out).values()}
    refused = rows[1e-9]
    assert "discard" in refused["error"]
    assert f"more than {MAX_STEPS} internal steps of h_karnopp = 1e-09 s" in refused["error"]
    assert math.isnan(refused["amplitude"]) and refused["map_period"] is None
    # The other runs are what they are alone: the refusal left nothing behind in the FMU instance.
    for h in (1e-3, 5e-4):
        alone = sweep.sweep(dict(REFUSED, grid={"h_karnopp": [h]}), fmu=fmu_path, workers=0).to_pylist()[0]
        assert rows[h]["error"] == "" and rows[h]["amplitude"] > 0
        assert all(same(value, rows[h][name]) for name, value in alone.items())
    # Counted as done: the same run fails the same way ...
    assert cli.main(argv) == 0 and "0 runs done, 3 already" in capsys.readouterr().out
    # ... unless asked: run again, it is refused again, with the same message, and recorded once.
    assert cli.main([*argv, "--retry-failed"]) == 0 and "1 runs done, 2 already" in capsys.readouterr().out
    assert {row["h_karnopp"]: row["error"] for row in stored_rows(out).values()}[1e-9] == refused["error"]


def test_retry_failed_replaces_the_failure(fmu_path, guid, serial, tmp_path, monkeypatch):
    """A run that failed for a passing reason (here made to fail once) is replaced by its retry."""
    spec = parse_spec(SPEC, guid)
    flaky, real_task = spec.runs[5].key, sweep.run_task
    monkeypatch.setattr(sweep, "run_task", lambda run, fmu: (run.key, failed_readings("out of memory"))
                        if run.key == flaky else real_task(run, fmu))
    assert run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied))["failed"] == 1
    monkeypatch.setattr(sweep, "run_task", real_task)
    assert stored_rows(tmp_path)[flaky]["error"] == "out of memory"
    assert run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied))["executed"] == 0
    assert run_sweep(spec, fmu_path, ResultStore(tmp_path, spec.varied), retry_failed=True) == {
        "executed": 1, "skipped": 7, "failed": 0}
    _same_rows(stored_rows(tmp_path), stored_rows(serial))  # the failure is gone from the parts too
    assert len(_parts(tmp_path)) == 1  # merged into one at the end of the retry


def test_a_run_that_kills_its_worker_is_recorded_as_lost():
    """A task whose worker dies every time it is given one (here: it exits the worker process) is recorded."""
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), dask_client(n_workers=1) as one:
        results = list(execute([3, 5], os._exit, one, lost=lambda code, error: (code, str(error))))
    assert sorted(code for code, _ in results) == [3, 5]
    assert all("all those workers died while running it" in message for _, message in results)
