"""Run the FMU in a fresh Python interpreter.

What ``phaseplane regress`` checks and writes is the FMU's own behaviour: a
child process that imports only :mod:`phaseplane.fmi.driver` runs it apart
from whatever the caller has imported or configured, and an FMU that crashes
takes the child down, not the caller, which reports it.
"""

import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from .driver import FmuError, FmuRunner


def run_isolated(fmu, runs):
    """Simulate ``runs`` on ``fmu`` in one fresh child process.

    Parameters
    ----------
    fmu : str or path-like
        The FMU file.
    runs : list of dict
        Keyword arguments of :meth:`FmuRunner.run`, except that ``M_ext`` is
        None or a table ``(times, values)``, held from each time to the next
        (see :func:`zero_order_hold`).

    Returns
    -------
    list
        Per run, the result dict of :meth:`FmuRunner.run`, or the message
        (str) of the FmuError the run raised.

    Raises
    ------
    ValueError
        If the FMU cannot be loaded (the message is FmuRunner's) or the child
        dies (e.g. the FMU crashes it).
    """
    with tempfile.TemporaryDirectory(prefix="fmu_process_") as tmp:
        exchange = Path(tmp) / "exchange.pickle"
        exchange.write_bytes(pickle.dumps((str(fmu), runs)))
        done = subprocess.run([sys.executable, "-m", __name__, str(exchange)], capture_output=True, text=True)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise ValueError(f"the FMU process for {fmu} failed (exit code {done.returncode}): {last}")
        outcome = pickle.loads(exchange.read_bytes())
    if isinstance(outcome, str):
        raise ValueError(outcome)
    return outcome


def zero_order_hold(times, values):
    """``f(t)``: the value of the last of ``times`` at or before ``t``.

    A step's start time may come out a rounding below its table time, hence
    the tolerance of 1e-9 of the table's spacing.
    """
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    slack = 1e-9 * float(np.min(np.diff(times))) if times.size > 1 else 0.0

    def held(t):
        return float(values[max(np.searchsorted(times, t + slack, side="right") - 1, 0)])
    return held


def _simulate_all(fmu, runs):
    try:
        runner = FmuRunner(fmu)
    except ValueError as e:
        return str(e)
    with runner:
        return [_simulate(runner, dict(run)) for run in runs]


def _simulate(runner, run):
    table = run.pop("M_ext", None)
    try:
        return runner.run(M_ext=None if table is None else zero_order_hold(*table), **run)
    except FmuError as e:
        return str(e)


if __name__ == "__main__":
    _exchange = Path(sys.argv[1])
    _exchange.write_bytes(pickle.dumps(_simulate_all(*pickle.loads(_exchange.read_bytes()))))
