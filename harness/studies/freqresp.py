"""Frequency response of the first harmonic: ``phaseplane freqresp``.

For each forcing amplitude M_w0 and angular frequency omega, one forced run
(on the Dask path of :mod:`phaseplane.studies.runs`) gives the first harmonic of alpha,
B1 sin(omega t - lag). B1/M_w0 and the lag against omega, one curve per
amplitude, are the describing-function view of the nonlinear variants: the
curves of a linear system coincide, and coincide with eq. (17),

    G(j omega) = G0 / ((j omega/omega_0)^2 + 2 xi j omega/omega_0 + 1),
    G0 = 1/k,  omega_0 = sqrt(k/J),  xi = mu / (2 sqrt(J k)),

which every plot overlays.
"""

import numpy as np
import pyarrow as pa

from .. import _validate
from ..analysis.linear_model import linear_response
from ..defaults import AMPLITUDES, N_OMEGA, OMEGA_MAX, OMEGA_MIN
from ..fmi.default_fmu import resolve_fmu
from .runners import fmu_guid
from .runs import execute, make_run, run_lost, run_task, study_client, task_fmu
from .settings import RunSettings



def frequencies(omega_min=OMEGA_MIN, omega_max=OMEGA_MAX, n=N_OMEGA):
    """``n`` log-spaced forcing frequencies from ``omega_min`` to ``omega_max`` (rad/s), as a tuple.

    Raises
    ------
    ValueError
        Unless 0 < omega_min <= omega_max and n is an integer >= 1.
    """
    omega_min = _validate.positive(omega_min, "omega_min")
    omega_max = _validate.positive(omega_max, "omega_max")
    _validate.require(omega_max >= omega_min, "omega_max", f">= omega_min = {omega_min!r}", omega_max)
    return tuple(np.geomspace(omega_min, omega_max, _validate.count(n, "n_omega")).tolist())


# The default frequencies: phaseplane.defaults' range (Table 1's omega_0 = 14.1 rad/s in the middle).
DEFAULT_OMEGAS = frequencies()


def frequency_response(omegas=DEFAULT_OMEGAS, amplitudes=AMPLITUDES, *, fmu=None, settings=None,
                       workers=None, scheduler=None, client=None, progress=False, **parameters) -> pa.Table:
    """First harmonic of alpha for every (M_w0, omega), with eq. (17) alongside.

    Parameters
    ----------
    omegas : sequence of float
        Forcing angular frequencies, rad/s, > 0 (default: 40 log-spaced from 2 to 40).
    amplitudes : sequence of float
        Forcing amplitudes M_w0, N.m, non-zero (default 0.5, 1, 2).
    fmu : str or path-like, optional
        The SteeringPendulum FMU (default: the package's own).
    settings : RunSettings, optional
        Transient, steady periods and steps per period of each run (default
        ``RunSettings()``).
    workers : int, optional
        Processes of a local Dask cluster (default: the CPU count); 0 runs
        serially in this process.
    scheduler : str, optional
        Address of a running Dask scheduler to use instead.
    client : distributed.Client, optional
        A Dask client of the caller's to run on instead.
    progress : bool
        Progress bar on stderr.
    **parameters
        Other parameter values (FMU, Table 1 or noise names), not M_w0 or omega.

    Returns
    -------
    pyarrow.Table
        One row per run, by amplitude then frequency: ``M_w0`` N.m, ``omega``
        rad/s, ``amplitude`` B1 rad, ``gain`` B1/M_w0 rad/N.m, ``phase`` lag
        rad, ``linear_gain`` and ``linear_phase`` of eq. (17) (rad/N.m, rad),
        ``thd``, ``map_classification``, ``error`` (empty, or why the run
        failed). ``.to_pandas()`` gives a DataFrame.
    """
    for amplitude in amplitudes:
        _validate.require(amplitude != 0, "amplitude M_w0", "non-zero (the gain is B1/M_w0)", amplitude)
    if {"M_w0", "Ampl", "omega", "Omega"} & parameters.keys():
        raise ValueError("M_w0 and omega are the axes of the frequency response: give them as amplitudes "
                         "and omegas, not as parameters")
    path = resolve_fmu(fmu)
    settings = settings or RunSettings()
    guid = fmu_guid(path)
    runs = [make_run({**parameters, "M_w0": a, "omega": w}, settings, guid) for a in amplitudes for w in omegas]
    with study_client(workers, scheduler, client) as client:
        readings = dict(execute(runs, run_task, client, progress, lost=run_lost, fmu=task_fmu(path, client)))
    rows = []
    for run in runs:
        p, r = run.parameters, readings[run.key]
        gain, lag = linear_response(p["omega"], p["J"], p["mu"], p["k"])
        rows.append({"M_w0": p["M_w0"], "omega": p["omega"], "amplitude": r["amplitude"],
                     "gain": r["amplitude"] / abs(p["M_w0"]), "phase": r["phase"], "linear_gain": gain,
                     "linear_phase": lag, "thd": r["thd"], "map_classification": r["map_classification"],
                     "error": r["error"]})
    return pa.Table.from_pylist(rows)
