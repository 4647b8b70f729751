"""One forced run of a study: its definition, its key, and its readings on a cached FMU instance.

A :class:`Run` holds everything that defines one simulation of a sweep,
frequency response or identification study; its key, a hash of that and of
the FMU's GUID, names its result. :func:`run_task` is the unit of work a Dask
worker (or this process, serially) executes on the process's cached FMU
instance (:mod:`~phaseplane.studies.runners`); :func:`execute` runs many,
:func:`task_fmu` tells them where their FMU is.
"""

import contextlib
import dataclasses
import hashlib
import json
import math
import sys

import numpy as np
import pyarrow as pa

from .._validate import is_int, require
from ..errors import FmuError
from ..analysis.readings import analyze
from ..model.parameters import ParameterError, check_parameters
from ..noise import add_noise, noise_sigma
from ..parameters import resolve
from .runners import cached_runner, close_runners, discard_runner
from .settings import N_HARMONICS, RunSettings

# The scalar readings of one run and their Arrow types, in column order.
READINGS = {
    "amplitude": pa.float64(),        # first harmonic of alpha, rad
    "phase": pa.float64(),            # its lag behind M_w, rad
    "loop_area": pa.float64(),        # closed integral of M_w d(alpha) per cycle, J
    "map_classification": pa.string(),
    "map_period": pa.int64(),         # N of a period-N reading, else null
    "thd": pa.float64(),
    "max_abs_alpha": pa.float64(),    # rad, over the steady periods
    "stick_fraction": pa.float64(),   # of the steady time, from the FMU's stuck output
    "error": pa.string(),             # empty, or the FMU's message when the run failed
}
NUMERIC_READINGS = [name for name, type_ in READINGS.items() if pa.types.is_integer(type_)
                    or pa.types.is_floating(type_)]

@dataclasses.dataclass(frozen=True)
class Run:
    """One simulation of a sweep: everything that defines it, and its key.

    Attributes
    ----------
    labels : dict
        The swept values by the names the specification used.
    parameters : dict
        Complete FMU start values (defaults filled in).
    noise : dict
        ``{"np": power}`` (rad^2/Hz) or ``{"sigma": sigma}`` (rad), or empty.
    settings : RunSettings
    key : str
        Hash of parameters, noise, settings and the FMU's GUID.
    """

    labels: dict
    parameters: dict
    noise: dict
    settings: RunSettings
    key: str


def make_run(values, settings, guid, labels=None):
    """The :class:`Run` of ``values`` (FMU, Table 1 or noise names), checked.

    Raises
    ------
    ValueError
        For an unknown name or a value the model does not allow.
    """
    fmu_values, noise = resolve(values)
    noise = {name: float(value) for name, value in noise.items()}
    try:
        full = check_parameters(fmu_values)
    except ParameterError as e:
        raise ValueError(str(e)) from None
    require(full["omega"] > 0, "omega (Omega)", "> 0 rad/s for a forced run", full["omega"])
    identity = {"parameters": full, "noise": noise, "settings": dataclasses.asdict(settings), "fmu": guid}
    key = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:20]
    return Run(dict(labels or {}), full, noise, settings, key)


def run_readings(runner, run):
    """Simulate ``run`` on ``runner`` and return its readings (keys of READINGS).

    A run the FMU refuses (FmuError) gives NaN readings and its message in
    ``error``, so one bad corner of a sweep does not stop the others.
    """
    s = run.settings
    omega = run.parameters["omega"]
    n_transient, period, step = s.timing(omega)
    try:
        record = runner.run(run.parameters, t_stop=(n_transient + s.periods) * period, step_size=step,
                            outputs=("alpha", "M_w", "stuck"))
    except FmuError as e:
        return failed_readings(str(e))
    sigma = noise_sigma(run.noise, step)
    alpha = add_noise(record["alpha"], sigma, seed=[s.seed, int(run.key, 16)]) if sigma else record["alpha"]
    t_transient = n_transient * period
    reading = analyze(record["time"], record["M_w"], alpha, omega, t_transient=t_transient,
                      noise_sigma=sigma, n_harmonics=N_HARMONICS, max_period=s.max_period)
    # The steady samples, the endpoint of the last period left out so that
    # each instant of the cycle counts once.
    steady = slice(n_transient * s.steps_per_period, -1)
    return {
        "amplitude": reading["first_harmonic"]["amplitude"],
        # A wheel that does not move has no phase (None): NaN in the table.
        "phase": _float_or_nan(reading["first_harmonic"]["phase"]),
        "loop_area": reading["loop_area"],
        "map_classification": reading["poincare"]["classification"],
        "map_period": reading["poincare"]["period"],
        "thd": _float_or_nan(reading["thd"]),
        "max_abs_alpha": float(np.max(np.abs(alpha[steady]))),
        "stick_fraction": float(np.mean(record["stuck"][steady])),
        "error": "",
    }


def _float_or_nan(value):
    return math.nan if value is None else float(value)


def failed_readings(message):
    """The readings of a run that failed: NaN or null, and ``message`` (not empty) as the error."""
    readings = {name: (None if type_ == pa.string() or pa.types.is_integer(type_) else math.nan)
                for name, type_ in READINGS.items()}
    return dict(readings, error=message or "failed")


def run_task(run, fmu):
    """Dask task: ``(key, readings)`` of one run on this process's cached FmuRunner on ``fmu``
    (a path, or on a Dask worker the :class:`~phaseplane.studies.runners.ShippedFmu` of :func:`task_fmu`)."""
    readings = run_readings(cached_runner(fmu), run)
    if readings["error"]:
        # The FMU may not recover from what it refused: the next run gets a new instance.
        discard_runner(fmu)
    return run.key, readings


def run_lost(run, error):
    """``(key, readings)`` of a run whose every worker died running it (``distributed.KilledWorker``)."""
    return run.key, failed_readings(f"the run killed every Dask worker it was given ({error})")


def task_fmu(fmu_path, client=None):
    """What the tasks are given to find the FMU: its path when serial (``client=None``), else the
    :class:`~phaseplane.studies.runners.ShippedFmu` sent to every worker of ``client``'s cluster."""
    if client is None:
        return str(fmu_path)
    from .cluster import ship_fmu  # imports distributed: only when Dask is used

    return ship_fmu(client, fmu_path)


def execute(tasks, function, client=None, progress=False, lost=None, **kwargs):
    """Yield ``function(task, **kwargs)`` for each task, in the order they finish.

    On ``client`` (Dask) the tasks run on its workers; with ``client=None``
    they run here, one after the other, on this process's cached runners.
    ``progress`` shows a tqdm bar on stderr. A task whose worker dies is
    run again on another (Dask's ``distributed.scheduler.allowed-failures``
    times); one that killed them all gives ``lost(task, error)``, or raises
    ``distributed.KilledWorker`` without ``lost``. Any other error of a task
    is raised here.
    """
    from tqdm import tqdm

    with tqdm(total=len(tasks), file=sys.stderr, disable=not progress, unit="run", smoothing=0.1) as bar:
        if client is None:
            try:
                for task in tasks:
                    yield function(task, **kwargs)
                    bar.update()
            finally:
                close_runners()
            return
        from distributed import KilledWorker, as_completed

        futures = client.map(function, tasks, pure=False, **kwargs)
        # Each future is dropped once its result is here: the workers then
        # forget it, and a worker lost later has nothing of it to recompute.
        pending = {future.key: (future, task) for future, task in zip(futures, tasks)}
        try:
            # The client's own loop: with two clients in one process (the
            # benchmark's), as_completed would otherwise wait on the newest one's.
            done = as_completed(futures, loop=client.loop, with_results=True, raise_errors=False)
            del futures
            for future, result in done:
                task = pending.pop(future.key)[1]
                if future.status != "finished":
                    yield _failure(future, result, task, lost, KilledWorker)
                else:
                    yield result
                bar.update()
        finally:
            client.cancel([future for future, _ in pending.values()])


def _failure(future, result, task, lost, KilledWorker):
    """``lost(task, error)`` for a task that killed its workers; raise any other error of a task."""
    if future.status == "cancelled":
        raise RuntimeError(f"the Dask scheduler cancelled task {future.key} (was it restarted?)")
    error = result[1]
    if lost is not None and isinstance(error, KilledWorker):
        return lost(task, error)
    raise error.with_traceback(result[2])


@contextlib.contextmanager
def study_client(workers=None, scheduler=None, client=None):
    """Where a study runs: ``client`` (a ``distributed.Client`` the caller holds), the client of
    ``scheduler``, of a LocalCluster of ``workers`` processes (default: the CPU count), or None
    (serially in this process) for ``workers=0``."""
    if client is not None:
        yield client
        return
    if workers is not None:
        require(is_int(workers) and workers >= 0, "workers", "an integer >= 0 (0: no Dask, serially in this process)",
                workers)
    if workers == 0 and not scheduler:
        yield None
        return
    from .cluster import dask_client  # imports distributed: only when Dask is used

    with dask_client(scheduler, workers) as client:
        yield client
