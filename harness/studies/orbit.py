"""Orbit (bifurcation) diagram of a tunable excitation parameter.

A tunable excitation parameter (M_w0, omega, phi or luz_gen) is stepped
through a list of values within one continuing simulation: at each value the
FMU is set mid-run and keeps stepping from the state the previous value left,
a transient is let pass, and the stroboscopic Poincaré map (alpha, alpha_dot
once per forcing period, at one forcing phase) is recorded. A period-p
response gives p points above its value, a chaotic one a vertical spread;
following the values up and then down shows coexisting responses (jumps,
hysteresis) that fresh runs from rest would miss.

When omega changes, phi is changed with it so that the forcing phase
omega*t + phi is continuous: the forcing changes its frequency, not its
phase, and the strobe instants stay on communication points.
"""

import dataclasses
import math

import numpy as np
import pyarrow as pa

from .._validate import require
from ..analysis.poincare import classify_map
from ..defaults import DIRECTION, ORBIT_PARAMETER, STROBE_PHASE
from ..fmi.default_fmu import resolve_fmu
from ..model.parameters import PARAMETERS
from ..parameters import resolve
from .runners import cached_runner
from .runs import execute, make_run, study_client, task_fmu
from .settings import RunSettings

TUNABLE = tuple(name for name, v in PARAMETERS.items() if v.variability == "tunable")
DIRECTIONS = ("up", "down", "both")


@dataclasses.dataclass(frozen=True)
class Branch:
    """One continuation through a list of values.

    Attributes
    ----------
    label : str
        ``"up"`` or ``"down"``.
    name : str
        The FMU name of the tunable parameter stepped.
    values : tuple of float
        Its values, in the order they are visited.
    parameters : dict
        Complete FMU start values of the other parameters.
    settings : RunSettings
        ``t_transient`` per value, ``periods`` = map points per value.
    strobe_phase : float
        Forcing phase omega*t + phi of the map instants, rad.
    """

    label: str
    name: str
    values: tuple
    parameters: dict
    settings: RunSettings
    strobe_phase: float = 0.0


def follow_branch(runner, branch):
    """Poincaré-map points of ``branch``, continuing from value to value on ``runner``.

    Returns
    -------
    list of dict
        Per map point: ``branch``, ``value``, ``index`` (period after the
        transient), ``alpha`` rad, ``alpha_dot`` rad/s, ``classification``
        of that value's map.
    """
    p = dict(branch.parameters, **{branch.name: branch.values[0]})
    runner.start(p)
    omega, phi = p["omega"], p["phi"]
    # First step: to the first strobe instant, so that whole periods of
    # whole steps keep every later strobe instant on a communication point.
    t = ((branch.strobe_phase - phi) % (2.0 * math.pi)) / omega
    if t > 0:
        runner.step(0.0, t)
    rows = []
    for i, value in enumerate(branch.values):
        if i and branch.name == "omega":
            phi = (phi + (omega - value) * t) % (2.0 * math.pi)
            runner.set("phi", phi)
            omega = value
        if i:
            runner.set(branch.name, value)
        t, points = _strobe(runner, t, omega, branch.settings)
        classification = classify_map(points, max_period=branch.settings.max_period)["classification"]
        rows.extend({"branch": branch.label, "value": value, "index": j, "alpha": float(a), "alpha_dot": float(v),
                     "classification": classification} for j, (a, v) in enumerate(points, start=1))
    return rows


def _strobe(runner, t, omega, settings):
    """Step from ``t`` through the transient and ``settings.periods`` periods; (end time, map points)."""
    n_transient, period, step = settings.timing(omega)
    if n_transient:
        t = float(runner.advance(t, t + n_transient * period, step, outputs=())["time"][-1])
    record = runner.advance(t, t + settings.periods * period, step, outputs=("alpha", "alpha_dot"))
    every = slice(settings.steps_per_period, None, settings.steps_per_period)
    return float(record["time"][-1]), np.column_stack([record["alpha"][every], record["alpha_dot"][every]])


def branch_task(branch, fmu):
    """Dask task: ``(label, rows)`` of one branch on this process's cached FmuRunner on ``fmu``
    (a path, or a :class:`~phaseplane.studies.runners.ShippedFmu` on a Dask worker)."""
    return branch.label, follow_branch(cached_runner(fmu), branch)


def orbit_diagram(name=ORBIT_PARAMETER, values=None, *, fmu=None, settings=None, direction=DIRECTION,
                  strobe_phase=STROBE_PHASE, workers=None, scheduler=None, client=None, progress=False,
                  **fixed) -> pa.Table:
    """Orbit diagram of the tunable parameter ``name`` over ``values``.

    Parameters
    ----------
    name : str
        A tunable parameter, FMU or Table 1 name: M_w0/Ampl (N.m),
        omega/Omega (rad/s), phi (rad), luz_gen/Luz_gen (N.m).
    values : sequence of float
        Its values; ``"up"`` visits them in this order, ``"down"`` reversed.
    fmu : str or path-like, optional
        The SteeringPendulum FMU (default: the package's own).
    settings : RunSettings, optional
        Transient per value (s) and ``periods`` = map points per value
        (default ``RunSettings()``).
    direction : {"up", "down", "both"}
        Branches to follow; ``"both"`` (the default) runs two, in parallel on Dask.
    strobe_phase : float
        Forcing phase omega*t + phi of the map instants, rad.
    workers, scheduler, client, progress
        Where to run, as for :func:`phaseplane.frequency_response`.
    **fixed
        Other parameter values (FMU or Table 1 names).

    Returns
    -------
    pyarrow.Table
        One row per map point, branch by branch: ``branch`` ("up" or
        "down"), ``value`` (of ``name``), ``index`` (period after the
        transient), ``alpha`` rad, ``alpha_dot`` rad/s, ``classification`` of
        that value's map.
    """
    fmu_name = tunable_name(name)
    require(direction in DIRECTIONS, "direction", f"one of {', '.join(DIRECTIONS)}", direction)
    if values is None or not len(values):
        raise ValueError("values is empty: give at least one value")
    if fixed.keys() & {name, fmu_name}:
        raise ValueError(f"{name} is the parameter the diagram varies: do not fix it too")
    settings = settings or RunSettings()
    # make_run checks every value and fills in the defaults (no key needed: no GUID).
    checked = [make_run({**fixed, fmu_name: v}, settings, guid="") for v in values]
    if checked[0].noise:
        raise ValueError("the orbit diagram adds no measurement noise: leave out np and sigma")
    labels = ("up", "down") if direction == "both" else (direction,)
    values = [float(v) for v in values]
    branches = [Branch(label, fmu_name, tuple(values if label == "up" else values[::-1]), checked[0].parameters,
                       settings, strobe_phase) for label in labels]
    path = resolve_fmu(fmu)
    with study_client(workers, scheduler, client) as client:
        results = dict(execute(branches, branch_task, client, progress, fmu=task_fmu(path, client)))
    return pa.Table.from_pylist([row for label in labels for row in results[label]])


def tunable_name(name):
    """FMU name of a tunable parameter given by either name; ValueError otherwise."""
    fmu_name = next(iter(resolve({name: 0.0})[0]), None)
    if fmu_name not in TUNABLE:
        allowed = ", ".join(f"{n} ({PARAMETERS[n].paper_name})" if PARAMETERS[n].paper_name else n for n in TUNABLE)
        raise ValueError(f"the orbit diagram steps a tunable parameter ({allowed}), not {name}: "
                         "for fixed parameters use phaseplane sweep")
    return fmu_name
