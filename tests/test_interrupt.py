"""Ctrl-C as a user gives it: a process started as they start it, sent SIGINT while the FMU runs. It stops
at once, with KeyboardInterrupt (the API) or one line and exit code 130 (the command), leaves no process
behind and stores nothing false: no run it interrupted is recorded as failed, and a restart runs it."""

import contextlib
import math
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pyarrow.parquet as pq
import pytest

from phaseplane.records import write_record
from phaseplane.simulation import simulate

# From SIGINT to the interrupted code's own reaction (its last line on stderr: the command's one line, the
# API's KeyboardInterrupt): the work stops at once, one FMI step being bounded to well under a second.
REACTION = 1.0
# From SIGINT to the process's exit: the reaction, then the interpreter leaving. Loose, for a loaded
# machine: before, the run went on for minutes (benchmarks/interrupt_latency.py times it).
PROMPT = 5.0
# What a shell reports as 130: the exit code, or death by SIGINT. CPython ends by SIGINT itself, after
# the command has printed its line and returned 130, when the Ctrl-C came during an import run by
# exec() of a string (numpy's "from numpy import *"): its flag of an unhandled KeyboardInterrupt is
# set there, though the interrupt was handled.
SHELL_130 = (130, -signal.SIGINT)


def children(pid):
    """The live (not zombie) processes whose parent is ``pid``."""
    found = []
    for entry in os.listdir("/proc"):
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue  # not a process, or gone
        if fields[0] != "Z" and int(fields[1]) == pid:
            found.append(int(entry))
    return found


def alive(pid):
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


class Interrupted:
    """A ``command`` started as a user starts it and sent SIGINT ``after`` s after it was ready: after it
    printed the line ``ready`` (if given), had ``workers`` child processes (if given) and ``until()`` was
    true (if given). ``repeat`` more
    SIGINTs follow at ``every`` s, as an impatient user presses Ctrl-C again. The signal goes to the whole
    process group as a terminal's Ctrl-C does (``group``), or to the process alone.

    Attributes: ``code`` (exit status), ``err`` (stderr), ``reaction`` (s from the first SIGINT to the
    last line on stderr), ``exit`` (s from it to the exit), ``workers`` (pids of the children it had).
    Asserts that no process of its group, and none of its workers, is left.
    """

    def __init__(self, command, after, env, group=True, ready=None, workers=0, until=None, repeat=0, every=0.05):
        child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                                 start_new_session=True)
        if ready is not None:
            assert child.stdout.readline().strip() == ready
        lines = []  # (time, line) of stderr
        readers = [threading.Thread(target=lambda: lines.extend((time.monotonic(), line) for line in child.stderr)),
                   threading.Thread(target=child.stdout.read)]
        for reader in readers:
            reader.start()
        self.workers = self._wait_for_workers(child, workers)
        while until is not None and not until():
            assert child.poll() is None, "the command ended before it was interrupted"
            time.sleep(0.02)
        time.sleep(after)
        sent = time.monotonic()
        for i in range(repeat + 1):
            time.sleep(every if i else 0.0)
            with contextlib.suppress(ProcessLookupError):
                (os.killpg if group else os.kill)(child.pid, signal.SIGINT)
        self.code = child.wait(timeout=120)
        self.exit = time.monotonic() - sent
        for reader in readers:
            reader.join(timeout=30)
        self.err = "".join(line for _, line in lines)
        self.reaction = lines[-1][0] - sent if lines else math.inf
        self._assert_nothing_left(child.pid, command)

    @staticmethod
    def _wait_for_workers(child, count, timeout=60.0):
        deadline = time.monotonic() + timeout
        while len(found := children(child.pid)) < count:
            assert child.poll() is None and time.monotonic() < deadline, f"{count} workers did not start"
            time.sleep(0.05)
        return found if count else []

    def _assert_nothing_left(self, pid, command):
        for _ in range(50):  # the group's other processes, and the workers, are gone too
            try:
                os.killpg(pid, 0)
            except ProcessLookupError:
                if not any(map(alive, self.workers)):
                    return
            time.sleep(0.1)
        pytest.fail(f"processes of {command} are left 5 s after it exited")


@pytest.fixture
def env():
    """The environment of a user's process."""
    return dict(os.environ)


def test_ctrl_c_stops_simulate_with_keyboard_interrupt_not_an_fmu_error(fmu_path, env, tmp_path):
    script = tmp_path / "long_run.py"
    script.write_text(textwrap.dedent(f"""
        import phaseplane as pp
        print("simulating", flush=True)
        try:
            pp.simulate(fmu={str(fmu_path)!r}, t_stop=2000.0, step=1e-3)
        except BaseException as e:
            print(type(e).__name__, e)
            raise
    """))
    run = Interrupted([sys.executable, str(script)], 1.0, env, group=False, ready="simulating")
    assert run.code == -signal.SIGINT and run.err.rstrip().endswith("KeyboardInterrupt"), run.err
    assert "FmuError" not in run.err
    assert run.reaction < REACTION and run.exit < PROMPT


SPEC = textwrap.dedent("""
    [fixed]
    Ampl = 1.0
    [grid]
    Luz = [0.0, 0.005, 0.01, 0.015]
    T_kin = [0.1, 0.2, 0.3]
    [run]
    t_transient = 10.0
    periods = 8
    steps_per_period = 256
""")


def _rows(out):
    table = pq.read_table(out / "parts")
    return dict(zip(table.column("key").to_pylist(), table.column("error").to_pylist()))


def test_ctrl_c_stops_a_serial_sweep_keeps_what_finished_and_a_restart_runs_the_rest(fmu_path, env, tmp_path):
    """pp.sweep in this process (workers=0), interrupted while a run steps the FMU, after one has finished."""
    spec, out = tmp_path / "sweep.toml", tmp_path / "out"
    spec.write_text(SPEC)
    script = tmp_path / "sweep.py"
    script.write_text(textwrap.dedent(f"""
        import phaseplane as pp
        from phaseplane.studies import sweep

        def told(run, fmu, run_task=sweep.run_task):  # says when each run is done
            result = run_task(run, fmu)
            print("run done", flush=True)
            return result

        sweep.run_task = told
        pp.sweep({str(spec)!r}, out={str(out)!r}, fmu={str(fmu_path)!r}, workers=0)
    """))
    run = Interrupted([sys.executable, str(script)], 0.2, env, ready="run done")
    assert run.code == -signal.SIGINT and run.err.rstrip().endswith("KeyboardInterrupt"), run.err
    assert run.reaction < REACTION and run.exit < PROMPT
    before = _rows(out)
    assert 0 < len(before) < 12 and not any(before.values())  # none recorded as failed
    restart = [sys.executable, "-m", "phaseplane", "sweep", str(spec), "--out", str(out), "--workers", "0",
               "--no-progress", "--fmu", str(fmu_path)]
    done = subprocess.run(restart, capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert f"{12 - len(before)} runs done, {len(before)} already in" in done.stdout
    after = _rows(out)
    assert len(after) == 12 and not any(after.values()) and before.keys() <= after.keys()


RUNS = 160


def test_ctrl_c_stops_the_sweep_command_and_records_no_run_as_failed(fmu_path, env, tmp_path):
    """4 x 40 runs (some 30 s in one process, so that they cannot all be done by then), interrupted once
    the first results are stored (after 10 s: run_sweep's flush_seconds): those that finished since are
    kept too, as done."""
    spec, out = tmp_path / "sweep.toml", tmp_path / "out"
    t_kin = ", ".join(f"{0.1 + 0.005 * i:.3f}" for i in range(RUNS // 4))
    spec.write_text(SPEC.replace("T_kin = [0.1, 0.2, 0.3]", f"T_kin = [{t_kin}]"))
    command = [sys.executable, "-m", "phaseplane", "sweep", str(spec), "--out", str(out), "--workers", "0",
               "--no-progress", "--fmu", str(fmu_path)]
    run = Interrupted(command, 0.5, env, until=lambda: any((out / "parts").glob("part-*.parquet")))
    assert run.code in SHELL_130 and run.err.endswith("phaseplane: interrupted\n"), run.err
    assert "Traceback" not in run.err and run.reaction < REACTION and run.exit < PROMPT
    rows = _rows(out)
    assert 0 < len(rows) < RUNS and not any(rows.values())  # none recorded as failed


@pytest.mark.parametrize("presses", [1, 50])
def test_ctrl_c_stops_the_paper_and_its_worker_processes(fmu_path, env, tmp_path, presses):
    """Once, and pressed again every 20 ms for a second while the command stops its workers and exits:
    the same one line (before, an atexit callback's traceback came after it, one time in three)."""
    command = [sys.executable, "-m", "phaseplane", "paper", "--out", str(tmp_path), "--fmu", str(fmu_path)]
    run = Interrupted(command, 1.0, env, workers=2, repeat=presses - 1, every=0.02)
    assert len(run.workers) == 2
    assert run.code in SHELL_130 and run.err.endswith("phaseplane: interrupted\n"), run.err
    assert "Traceback" not in run.err and run.reaction < REACTION and run.exit < PROMPT
    assert not (tmp_path / "summary.json").exists()


@pytest.fixture(scope="module")
def record(fmu_path, tmp_path_factory):
    """A forced record of variant 4 with measurement noise, 60 s at 2 ms; the identification's compiled
    solver in the cache (the commands would otherwise compile it first, and say so)."""
    from phaseplane.identification.compiled import solver

    solver()
    r = simulate(fmu_path, t_stop=60.0, step=0.002, omega=3.0, np=5e-10)
    path = tmp_path_factory.mktemp("record") / "record.csv"
    write_record(path, {"time": r["time"], "M_w": r["M_w"], "alpha": r["alpha"]})
    return path


@pytest.mark.parametrize("command", ["run", "identify", "diagnose"])
def test_ctrl_c_stops_the_other_simulating_commands_with_one_line(fmu_path, env, record, tmp_path, command):
    arguments = {"run": ["--t-stop", "2000", "--step", "1e-3", "--out", str(tmp_path), "--fmu", str(fmu_path)],
                 "identify": [str(record), "--no-progress"], "diagnose": [str(record), "--no-progress"]}[command]
    run = Interrupted([sys.executable, "-m", "phaseplane", command, *arguments], 2.0, env)
    assert run.code in SHELL_130 and run.err == "phaseplane: interrupted\n", (run.code, run.err)
    assert run.reaction < REACTION and run.exit < PROMPT


def test_ctrl_c_pressed_again_while_run_frees_the_fmu_gives_the_same_one_line(fmu_path, env, tmp_path):
    command = [sys.executable, "-m", "phaseplane", "run", "--t-stop", "2000", "--step", "1e-3", "--out",
               str(tmp_path), "--fmu", str(fmu_path)]
    run = Interrupted(command, 2.0, env, repeat=50, every=0.02)
    assert run.code in SHELL_130 and run.err == "phaseplane: interrupted\n", (run.code, run.err)
    assert run.exit < PROMPT
