"""What an FMI host gets from each build of SteeringPendulum for the calls of issue 16: the call, the status
returned, the message logged, side by side for the FMUs given (e.g. a build of d763da9 and this tree's).

The host is fmpy through this tree's driver (phaseplane.fmi.driver.FmuRunner, whose log collects what
the FMU logs), calling the FMI functions the items are about itself:

- fmi2Instantiate with a wrong and with a NULL GUID;
- fmi2SetupExperiment and fmi2ExitInitializationMode in step mode (and whether the run then goes on
  where it was);
- a serialized state tampered with (J = -1, M_TS0 = -5, k = NaN, time = NaN, an empty parameter table;
  rewritten with a valid checksum, as a tool that edits states would), and the bytes of another build
  (those the next FMU given serialized), deserialized and set (and what J then reads);
- a refused partial state (the solver's alpha_a left out), then fmi2DoStep;
- KeyboardInterrupt raised in the model's do_step (what the host gets);
- a hand-edited copy of the FMU (J's default doubled in its bundled Python) loaded after the original in
  the same process: does it run its own code;
- with ``--cache-python PYTHON`` (an install's interpreter, repeatable): the install's cached default FMU
  truncated, or zero bytes, then used again::

    python benchmarks/fmu_trust.py /tmp/old/dist/SteeringPendulum.fmu dist/SteeringPendulum.fmu \\
        --cache-python /tmp/old/.venv/bin/python --cache-python .venv/bin/python
"""

import argparse
import ctypes
import hashlib
import json
import subprocess
import sys
import tempfile
import textwrap
import zipfile
from pathlib import Path

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2CoSimulation, fmi2False, fmi2True

from phaseplane.fmi.driver import FmuRunner

STATUS = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}
H = 1e-3
T_SAVE = 0.1  # s: where the state is taken (Table 1, forced from rest: stuck until t = asin(0.2) s)
T_MOVING = 0.3  # s: moving, for the runs that must show where they are
# The bundled parameter table's line of J, and the hand edit of it (test_own_code.py's).
ORIGINAL, ALTERED = '_p("J", 0.5, "kg.m2"', '_p("J", 1.0, "kg.m2"'


def call(runner, function, *args):
    """(status text, what the FMU logged) of one fmpy-wrapped FMI call on the runner's instance."""
    del runner.log[:]
    try:
        status = STATUS[getattr(runner.fmu, function)(*args)]
    except FMICallException as e:
        status = STATUS.get(e.status, str(e.status))
    return status, _logged(runner)


def _logged(runner):
    """The first line of each message the FMU logged since the last call began."""
    return " / ".join(message.strip().splitlines()[0] for _, message in runner.log if message.strip()) or "nothing"


def alpha(runner, t):
    """alpha after stepping the running instance from ``t`` to T_MOVING (the steps' own errors raised)."""
    return float(runner.advance(t, T_MOVING, H)["alpha"][-1])


# --- instantiation ------------------------------------------------------------------------------------

def instantiate(runner, guid):
    """fmi2Instantiate of a second instance with ``guid`` (bytes or None): (what it returned, log)."""
    fmu = runner.fmu
    resources = Path(runner.unzip_dir, "resources").as_uri().encode()
    del runner.log[:]
    component = fmu.fmi2Instantiate(b"trust", fmi2CoSimulation, guid, resources, ctypes.byref(runner._callbacks),
                                    fmi2False, fmi2True)
    logged = _logged(runner)
    if component:
        fmu.fmi2FreeInstance(component)
    return ("NULL" if not component else "an instance"), logged


# --- the state machine ----------------------------------------------------------------------------------

def in_step_mode(runner, function):
    """``function`` called at T_SAVE in step mode: status, log, and whether the run goes on where it was."""
    runner.start({})
    runner.advance(0.0, T_SAVE, H)
    args = (runner.fmu.component, fmi2False, 0.0, 0.0, fmi2False, 0.0) if function == "fmi2SetupExperiment" \
        else (runner.fmu.component,)
    status, logged = call(runner, function, *args)
    try:
        after = alpha(runner, T_SAVE)
    except Exception as e:
        return status, logged, f"the next step fails: {str(e).splitlines()[0][:120]}"
    return status, logged, "the run goes on where it was" if after == _uninterrupted(runner) else \
        f"the run is not where it was: alpha({T_MOVING} s) = {after!r} rad, not {_uninterrupted(runner)!r}"


def _uninterrupted(runner):
    """alpha(T_MOVING) of the same steps with no call between them."""
    runner.start({})
    runner.advance(0.0, T_SAVE, H)
    return alpha(runner, T_SAVE)


# --- serialized states ---------------------------------------------------------------------------------

def saved(runner):
    """The serialized state of a run at T_SAVE."""
    runner.start({})
    runner.advance(0.0, T_SAVE, H)
    state = runner.fmu.getFMUstate()
    data = bytes(runner.fmu.serializeFMUstate(state))
    runner.fmu.freeFMUstate(state)
    return data


def edited(data, change):
    """``data`` with its model's state (a JSON dict) changed by ``change``, rewritten whole: the plain JSON
    of older builds, or header, JSON payload and SHA-256 line (after the machine-state line) of newer ones."""
    if data.startswith(b"{"):
        model = json.loads(data)
        change(model)
        return json.dumps(model).encode()
    line, _, rest = data.partition(b"\n")
    header, _, text = rest.rpartition(b"\nsha256 ")[0].partition(b"\n")
    payload = json.loads(text)
    change(payload["model"])
    body = header + b"\n" + json.dumps(payload).encode()
    return line + b"\n" + body + b"\nsha256 " + hashlib.sha256(body).hexdigest().encode() + b"\n"


def _parameter(name, value):
    return lambda model: model["parameters"].__setitem__(name, value)


TAMPERED = {
    "J = -1": _parameter("J", -1.0),
    "M_TS0 = -5": _parameter("M_TS0", -5.0),
    "k = NaN": _parameter("k", float("nan")),
    "time = NaN": lambda model: model.__setitem__("time", float("nan")),
    "empty parameter table": lambda model: model.__setitem__("parameters", {}),
}


def set_state(runner, data):
    """Deserialize and set ``data``: (status of each call, log, what J then reads)."""
    statuses, logs = [], []
    del runner.log[:]
    try:
        state = runner.fmu.deSerializeFMUstate(data)
    except FMICallException as e:
        statuses.append(f"fmi2DeSerializeFMUstate {STATUS[e.status]}")
        state = None
    else:
        statuses.append("fmi2DeSerializeFMUstate fmi2OK")
    logs.append(_logged(runner))
    if state is not None:
        status, logged = call(runner, "fmi2SetFMUstate", runner.fmu.component, state)
        statuses.append(f"fmi2SetFMUstate {status}")
        logs.append(logged)
        runner.fmu.freeFMUstate(state)
    J = (ctypes.c_double * 1)()
    status, logged = call(runner, "fmi2GetReal", runner.fmu.component,
                          (ctypes.c_uint * 1)(runner.variables["J"].valueReference), 1, J)
    reads = f"J then reads {J[0]!r}" if status == "fmi2OK" else f"J then cannot be read: {status}, logged: {logged}"
    return ", ".join(statuses), " / ".join(m for m in logs if m != "nothing") or "nothing", reads


def partial_then_step(runner):
    """A state of T_SAVE without the solver's alpha_a, set (refused, at least when set) at T_MOVING; then
    fmi2DoStep from T_MOVING, where the instance was."""
    data = edited(saved(runner), lambda model: model["solver"].pop("alpha_a"))
    runner.advance(T_SAVE, T_MOVING, H)
    statuses, logged, _ = set_state(runner, data)
    status, step_logged = call(runner, "fmi2DoStep", runner.fmu.component, T_MOVING, H, fmi2True)
    return statuses, logged, f"then fmi2DoStep from t = {T_MOVING} s: {status}, logged: {step_logged}"


# --- KeyboardInterrupt in the model -------------------------------------------------------------------

def interrupted_step(runner, fmu_path):
    """fmi2DoStep while the model's do_step raises KeyboardInterrupt: what the host gets, and the log."""
    with zipfile.ZipFile(fmu_path) as z:
        module = next(Path(n).stem for n in z.namelist() if n.startswith("resources/") and n.endswith("_fmi2slave.py"))
    slave = sys.modules[module].SteeringPendulum
    original = slave.do_step

    def do_step(self, current_time, step_size):
        raise KeyboardInterrupt
    runner.start({})
    slave.do_step = do_step
    del runner.log[:]
    try:
        got = STATUS[runner.fmu.fmi2DoStep(runner.fmu.component, 0.0, H, fmi2True)]
    except FMICallException as e:
        got = f"FMICallException ({STATUS[e.status]})"
    except KeyboardInterrupt:
        got = "KeyboardInterrupt"
    finally:
        slave.do_step = original
    return f"the host gets {got}", _logged(runner), ""


# --- the hand-edited FMU -------------------------------------------------------------------------------

ALONE = textwrap.dedent("""
    import sys
    from phaseplane.fmi.driver import FmuRunner
    with FmuRunner(sys.argv[1]) as runner:
        print(repr(float(runner.run({}, 2.0, 1e-3)["alpha"][-1])))
""")


def hand_edited(fmu_path, runner, tmp):
    """The edited copy run after the original in this process, against the edited copy alone."""
    target = Path(tmp, "edited", Path(fmu_path).name)
    target.parent.mkdir(exist_ok=True)
    with zipfile.ZipFile(fmu_path) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename.startswith("resources/steering_pendulum_") and info.filename.endswith("/parameters.py"):
                data = data.replace(ORIGINAL.encode(), ALTERED.encode())
            zout.writestr(info, data)
    alone = float(subprocess.run([sys.executable, "-c", ALONE, str(target)], capture_output=True, text=True,
                                 check=True).stdout)
    runner.run({}, 2.0, H)  # the original, loaded and run first
    with FmuRunner(target) as copy:
        logged = _logged(copy)  # what its instantiation logged
        after = float(copy.run({}, 2.0, H)["alpha"][-1])
    verdict = "runs its own code" if after == alone else "runs the original's code"
    return verdict, logged, f"alpha(2 s) = {after!r} rad; alone {alone!r}"


# --- the cache -----------------------------------------------------------------------------------------

CACHE = textwrap.dedent("""
    import os, shutil, sys, warnings
    from pathlib import Path
    cache, damage = sys.argv[1], sys.argv[2]
    os.environ["PHASEPLANE_CACHE"] = cache
    from phaseplane.fmi.default_fmu import default_fmu
    from phaseplane.fmi.driver import FmuRunner
    fmu = default_fmu()
    fmu.write_bytes(fmu.read_bytes()[: fmu.stat().st_size // 2] if damage == "truncated" else b"")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with FmuRunner(default_fmu()) as runner:
                runner.run({}, 0.01, 1e-3)
            print("runs" + "".join(f"; warned: {w.message}" for w in caught))
        except Exception as e:
            print(f"{type(e).__name__}: {str(e).splitlines()[0]}")
""")


def cache_row(python, damage, tmp):
    done = subprocess.run([python, "-c", CACHE, str(Path(tmp, f"cache-{abs(hash(python))}")), damage],
                          capture_output=True, text=True)
    return (done.stdout.strip() or done.stderr.strip().splitlines()[-1])[:400]


# --- the table -----------------------------------------------------------------------------------------

def items(paths):
    """Item -> (the call, function(runner, fmu_path, other_path, tmp) -> (status, logged, effect))."""
    def tampered(change):
        return lambda runner, *_: set_state(runner, edited(saved(runner), change))

    def another_build(runner, _path, other, _tmp):
        with FmuRunner(other) as runner_of_other:
            data = saved(runner_of_other)
        saved(runner)
        return set_state(runner, data)

    table = {
        "wrong GUID": ("fmi2Instantiate(..., fmuGUID='{00000000-...}')",
                       lambda runner, *_: (*instantiate(runner, b"{00000000-0000-0000-0000-000000000000}"), "")),
        "NULL GUID": ("fmi2Instantiate(..., fmuGUID=NULL)", lambda runner, *_: (*instantiate(runner, None), "")),
        "fmi2SetupExperiment in step mode": (f"at t = {T_SAVE} s, after steps",
                                             lambda runner, *_: in_step_mode(runner, "fmi2SetupExperiment")),
        "fmi2ExitInitializationMode in step mode": (f"at t = {T_SAVE} s, after steps",
                                                    lambda runner, *_: in_step_mode(runner,
                                                                                    "fmi2ExitInitializationMode")),
        **{f"state with {name}": ("fmi2DeSerializeFMUstate, fmi2SetFMUstate", tampered(change))
           for name, change in TAMPERED.items()},
    }
    if len(paths) > 1:
        table["the state of another build"] = ("fmi2DeSerializeFMUstate, fmi2SetFMUstate (the next FMU's bytes)",
                                               another_build)
    table.update({
        "refused partial state, then doStep": ("a state without the solver's alpha_a, then fmi2DoStep",
                                               lambda runner, *_: partial_then_step(runner)),
        "KeyboardInterrupt in the model": ("fmi2DoStep, the model's do_step raising it",
                                           lambda runner, path, *_: interrupted_step(runner, path)),
        "hand-edited FMU after the original": ("J's default doubled in the bundled parameters.py, loaded second",
                                               lambda runner, path, _other, tmp: hand_edited(path, runner, tmp)),
    })
    return table


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmus", nargs="+", metavar="FMU", help="SteeringPendulum FMUs to ask (side by side)")
    parser.add_argument("--cache-python", action="append", default=[],
                        help="an install's Python whose cached default FMU is damaged and used again (repeatable)")
    args = parser.parse_args()
    labels = [f"[{i + 1}] {path}" for i, path in enumerate(args.fmus)]
    print("\n".join(labels))
    with tempfile.TemporaryDirectory(prefix="fmu-trust-") as tmp:
        runners = [FmuRunner(path) for path in args.fmus]
        for item, (what, ask) in items(args.fmus).items():
            print(f"\n{item}: {what}")
            for i, (runner, path) in enumerate(zip(runners, args.fmus)):
                other = args.fmus[(i + 1) % len(args.fmus)]
                try:
                    status, logged, effect = ask(runner, path, other, tmp)
                except Exception as e:  # the host's own view of a failure the item did not foresee
                    status, logged, effect = f"{type(e).__name__}: {str(e).splitlines()[0][:200]}", "", ""
                print(f"  [{i + 1}] {status} | logged: {logged[:400]}" + (f" | {effect}" if effect else ""))
        for damage in ("truncated", "zero bytes"):
            if args.cache_python:
                print(f"\ncached default FMU {damage}, then used again:")
            for python in args.cache_python:
                print(f"  {python}: {cache_row(python, damage, tmp)}")
        for runner in runners:
            runner.close()


if __name__ == "__main__":
    main()
