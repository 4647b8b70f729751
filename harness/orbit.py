"""Orbit (bifurcation) diagram: ``phaseplane orbit``.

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
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv

from steering_pendulum.parameters import PARAMETERS

from . import parameters as names
from .poincare import classify_map
from .sweep import (RunSettings, add_study_options, cached_runner, client_from_args, execute, float_list, make_run,
                    model_values, run_settings)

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


def branch_task(branch, fmu_path):
    """Dask task: ``(label, rows)`` of one branch on this worker's cached FmuRunner."""
    return branch.label, follow_branch(cached_runner(fmu_path), branch)


def orbit_diagram(fmu_path, name, values, fixed=None, settings=RunSettings(), direction="up", strobe_phase=0.0,
                  client=None, progress=False):
    """Orbit diagram of the tunable parameter ``name`` over ``values``.

    Parameters
    ----------
    fmu_path : path-like
        The SteeringPendulum FMU.
    name : str
        A tunable parameter, FMU or Table 1 name: M_w0/Ampl (N.m),
        omega/Omega (rad/s), phi (rad), luz_gen/Luz_gen (N.m).
    values : sequence of float
        Its values; ``"up"`` visits them in this order, ``"down"`` reversed.
    fixed : dict, optional
        Other parameter values (FMU or Table 1 names).
    settings : RunSettings
        Transient per value (s) and ``periods`` = map points per value.
    direction : {"up", "down", "both"}
        Branches to follow; ``"both"`` runs two, in parallel on Dask.
    strobe_phase : float
        Forcing phase of the map instants, rad.
    client : distributed.Client, optional
        Where to run (None: serially in this process).
    progress : bool
        Progress bar (per branch) on stderr.

    Returns
    -------
    list of dict
        The rows of :func:`follow_branch`, branch by branch.
    """
    fmu_name = _tunable(name)
    if direction not in DIRECTIONS:
        raise ValueError(f"direction {direction!r} is not allowed: it must be one of {', '.join(DIRECTIONS)}")
    if not values:
        raise ValueError("values is empty: give at least one value")
    fixed = dict(fixed or {})
    if fixed.keys() & {name, fmu_name}:
        raise ValueError(f"{name} is the parameter the diagram varies: do not fix it too")
    # make_run checks every value and fills in the defaults (no key needed: no GUID).
    checked = [make_run({**fixed, fmu_name: v}, settings, guid="") for v in values]
    if checked[0].noise:
        raise ValueError("the orbit diagram adds no measurement noise: leave out np and sigma")
    labels = ("up", "down") if direction == "both" else (direction,)
    branches = [Branch(label, fmu_name, tuple(values if label == "up" else values[::-1]), checked[0].parameters,
                       settings, strobe_phase) for label in labels]
    results = dict(execute(branches, branch_task, client, progress, fmu_path=str(fmu_path)))
    return [row for label in labels for row in results[label]]


def _tunable(name):
    """FMU name of a tunable parameter given by either name; ValueError otherwise."""
    fmu_name = next(iter(names.resolve({name: 0.0})[0]), None)
    if fmu_name not in TUNABLE:
        allowed = ", ".join(f"{n} ({PARAMETERS[n].paper_name})" if PARAMETERS[n].paper_name else n for n in TUNABLE)
        raise ValueError(f"the orbit diagram steps a tunable parameter ({allowed}), not {name}: "
                         "for fixed parameters use phaseplane sweep")
    return fmu_name


def write_outputs(rows, name, out_dir):
    """``orbit.csv`` and ``orbit.png`` in ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path, png_path = out_dir / "orbit.csv", out_dir / "orbit.png"
    table = pa.Table.from_pylist(rows).rename_columns(["branch", name, "index", "alpha", "alpha_dot",
                                                       "classification"])
    pacsv.write_csv(table, csv_path)
    plot(rows, name, png_path)
    return csv_path, png_path


def plot(rows, name, path):
    """Map alpha against the stepped value, one colour per branch (PNG)."""
    from matplotlib.figure import Figure  # no pyplot: no display or backend needed

    fig = Figure(figsize=(6.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for label, marker in (("up", "o"), ("down", "x")):
        points = [(row["value"], row["alpha"]) for row in rows if row["branch"] == label]
        if points:
            ax.plot(*zip(*points), marker, ms=2, ls="none", alpha=0.6, label=f"{label}")
    unit = PARAMETERS[_tunable(name)].unit
    ax.set(xlabel=f"{name} ({unit})", ylabel="alpha at the strobe phase (rad)", title="Orbit diagram")
    ax.legend(title="values stepped", fontsize=8)
    fig.savefig(path, dpi=100)


def register(subparsers):
    parser = subparsers.add_parser(
        "orbit", help="orbit (bifurcation) diagram: Poincaré-map alpha against omega or M_w0",
        description="Step a tunable excitation parameter through its values in one continuing simulation "
                    "(each value starts from the previous end state), record the stroboscopic map after each "
                    "transient; writes orbit.csv and orbit.png to DIR.")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory of the results")
    parser.add_argument("--parameter", default="omega",
                        help=f"the tunable parameter stepped ({', '.join(TUNABLE)} or Table 1 names; "
                             "default omega)")
    parser.add_argument("--values", type=float_list, metavar="V1,V2,...", help="its values (instead of the range)")
    parser.add_argument("--start", type=float, help="first value of a range")
    parser.add_argument("--stop", type=float, help="last value of a range")
    parser.add_argument("--num", type=int, default=50, help="values in the range (default 50)")
    parser.add_argument("--direction", choices=DIRECTIONS, default="both",
                        help="step the values up, down or both (two branches; default both)")
    parser.add_argument("--strobe-phase", type=float, default=0.0, metavar="RAD",
                        help="forcing phase omega*t + phi of the map instants, rad (default 0)")
    add_study_options(parser, "map points (forcing periods) recorded per value")
    parser.set_defaults(func=main)


def main(args):
    from .cli import UsageError, fmu_path

    values = args.values
    if values is None:
        if args.start is None or args.stop is None or args.num < 1:
            raise UsageError("give --values, or --start and --stop (and --num >= 1)")
        values = np.linspace(args.start, args.stop, args.num).tolist()
    path = fmu_path(args.fmu)
    with client_from_args(args) as client:
        rows = orbit_diagram(path, args.parameter, values, model_values(args), run_settings(args), args.direction,
                             args.strobe_phase, client, progress=not args.no_progress)
    paths = write_outputs(rows, args.parameter, args.out)
    print(f"{len(rows)} map points; wrote {', '.join(map(str, paths))}")
    return 0
