"""Parameter sweeps of the FMU on Dask: ``phaseplane sweep SPEC.toml --out DIR``.

A sweep specification (TOML) names a grid (cartesian product) or a seeded
random sample over any FMU parameters (FMU or Table 1 names) and the
excitation (``Ampl``/``M_w0``, ``Omega``/``omega``, ``phi``, ``Luz_gen``,
the measurement noise ``np`` or ``sigma``)::

    [fixed]                     # held in every run
    K = 100
    [grid]                      # cartesian product of the lists
    Luz = [0.0, 0.005, 0.01]
    T_kin = {start = 0.0, stop = 0.2, num = 5}
    # or: [random] n = 200, seed = 1, Luz = [0.0, 0.02], Omega = {low = 1, high = 30, log = true}
    [run]
    t_transient = 40.0          # s, rounded up to whole forcing periods
    periods = 20                # steady periods analysed
    steps_per_period = 64       # communication steps per forcing period
    [[heatmap]]
    reading = "amplitude"
    x = "Luz"
    y = "T_kin"

Each run gives the scalar readings of :func:`harness.analysis.analyze` plus
the largest |alpha| and the fraction of time stuck, over the steady periods.
Runs execute on Dask workers (by default a :class:`distributed.LocalCluster`
of worker processes started here), each worker reusing one FMU instance.
Results are appended to ``DIR/parts/*.parquet`` and ``DIR/results.csv`` as
they arrive; a run is identified by a hash of everything that defines it, so
a sweep started again on the same ``DIR`` runs only what is missing.
"""

import argparse
import contextlib
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
from fmpy import read_model_description

from steering_pendulum.parameters import ParameterError, check_parameters

from . import parameters as names
from .analysis import analyze
from .driver import FmuError, FmuRunner
from .noise import add_noise, sigma_from_power

# THD is read from this many harmonics; a period needs more than twice as
# many samples to resolve them.
N_HARMONICS = 10
MIN_STEPS_PER_PERIOD = 2 * N_HARMONICS + 2

# The scalar readings of one run and their Arrow types, in column order.
READINGS = {
    "amplitude": pa.float64(),        # first harmonic of alpha, rad
    "phase": pa.float64(),            # its lag behind M_w, rad
    "loop_area": pa.float64(),        # closed integral of M_w d(alpha) per cycle, J
    "map_classification": pa.string(),
    "map_period": pa.int64(),         # null when not periodic
    "thd": pa.float64(),
    "max_abs_alpha": pa.float64(),    # rad, over the steady periods
    "stick_fraction": pa.float64(),   # of the steady time, from the FMU's stuck output
    "error": pa.string(),             # empty, or the FMU's message when the run failed
}
NUMERIC_READINGS = [name for name, type_ in READINGS.items() if pa.types.is_integer(type_)
                    or pa.types.is_floating(type_)]

SPEC_TABLES = ("fixed", "grid", "random", "run", "heatmap")


@dataclasses.dataclass(frozen=True)
class RunSettings:
    """How long and how finely each run is simulated and read.

    Parameters
    ----------
    t_transient : float
        Time left out as the transient, s; rounded up to whole forcing periods.
        The default 40 s lets Table 1's free motion (decay rate mu/(2J) =
        0.5 1/s) fall by e^-20.
    periods : int
        Steady forcing periods simulated and analysed after the transient.
    steps_per_period : int
        Communication steps per forcing period; the exact solver does not
        depend on it, and whole periods put the stroboscopic instants on samples.
    max_period : int
        Largest period the Poincaré-map reading tries.
    seed : int
        Seed of the measurement noise (combined with each run's key).
    """

    t_transient: float = 40.0
    periods: int = 20
    steps_per_period: int = 64
    max_period: int = 16
    seed: int = 0

    def __post_init__(self):
        _require(math.isfinite(self.t_transient) and self.t_transient >= 0, "run.t_transient",
                 "a number of seconds >= 0", self.t_transient)
        _require(_is_int(self.periods) and self.periods >= 2, "run.periods", "an integer >= 2", self.periods)
        _require(_is_int(self.steps_per_period) and self.steps_per_period >= MIN_STEPS_PER_PERIOD,
                 "run.steps_per_period", f"an integer >= {MIN_STEPS_PER_PERIOD} (to resolve {N_HARMONICS} "
                 "harmonics)", self.steps_per_period)
        _require(_is_int(self.max_period) and self.max_period >= 1, "run.max_period", "an integer >= 1",
                 self.max_period)
        _require(_is_int(self.seed) and self.seed >= 0, "run.seed", "an integer >= 0", self.seed)

    def timing(self, omega):
        """(transient periods, forcing period T in s, step in s) for forcing at ``omega`` (rad/s)."""
        period = 2.0 * math.pi / omega
        # The slack keeps a transient of exactly n periods at n despite rounding.
        n_transient = math.ceil(self.t_transient / period - 1e-9)
        return n_transient, period, period / self.steps_per_period


def _is_int(value):
    return isinstance(value, int) and not isinstance(value, bool)


def _require(ok, key, allowed, value):
    if not ok:
        raise ValueError(f"{key} = {value!r} is not allowed: it must be {allowed}")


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
    fmu_values, noise = names.resolve(values)
    noise = {name: float(value) for name, value in noise.items()}
    try:
        full = check_parameters(fmu_values)
    except ParameterError as e:
        raise ValueError(str(e)) from None
    _require(full["omega"] > 0, "omega (Omega)", "> 0 rad/s for a forced run", full["omega"])
    identity = {"parameters": full, "noise": noise, "settings": dataclasses.asdict(settings), "fmu": guid}
    key = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:20]
    return Run(dict(labels or {}), full, noise, settings, key)


def fmu_guid(fmu_path):
    """The GUID of the FMU's model description (part of every run key)."""
    return read_model_description(str(fmu_path)).guid


# ---------------------------------------------------------------- one run

_RUNNERS = {}  # FMU path -> FmuRunner of this process (a Dask worker, or the client when serial)


def cached_runner(fmu_path):
    """This process's FmuRunner on ``fmu_path``, made on first use and reused (reset per run)."""
    fmu_path = str(fmu_path)
    if fmu_path not in _RUNNERS:
        _RUNNERS[fmu_path] = FmuRunner(fmu_path)
    return _RUNNERS[fmu_path]


def close_runners():
    """Close every cached FmuRunner of this process (frees the instances, deletes extracted files)."""
    while _RUNNERS:
        _RUNNERS.popitem()[1].close()


def simulate(runner, run):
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
        return dict(_failed(), error=str(e))
    sigma = _noise_sigma(run.noise, step)
    alpha = add_noise(record["alpha"], sigma, seed=[s.seed, int(run.key, 16)]) if sigma else record["alpha"]
    t_transient = n_transient * period
    reading = analyze(record["time"], record["M_w"], alpha, omega, t_transient=t_transient,
                      noise_sigma=sigma, n_harmonics=N_HARMONICS, max_period=s.max_period)
    # The steady samples, the endpoint of the last period left out so that
    # each instant of the cycle counts once.
    steady = slice(n_transient * s.steps_per_period, -1)
    return {
        "amplitude": reading["first_harmonic"]["amplitude"],
        "phase": float(reading["first_harmonic"]["phase"]),
        "loop_area": reading["loop_area"],
        "map_classification": reading["poincare"]["classification"],
        "map_period": reading["poincare"]["period"],
        "thd": reading["thd"],
        "max_abs_alpha": float(np.max(np.abs(alpha[steady]))),
        "stick_fraction": float(np.mean(record["stuck"][steady])),
        "error": "",
    }


def _failed():
    return {name: (None if type_ == pa.string() or pa.types.is_integer(type_) else math.nan)
            for name, type_ in READINGS.items()}


def _noise_sigma(noise, sample_time):
    """Noise standard deviation, rad; a power np is sampled at the record's step (Simulink's convention)."""
    if "np" in noise:
        return sigma_from_power(noise["np"], sample_time)
    return noise.get("sigma", 0.0)


def run_task(run, fmu_path):
    """Dask task: ``(key, readings)`` of one run on this worker's cached FmuRunner."""
    readings = simulate(cached_runner(fmu_path), run)
    if readings["error"]:
        # The FMU may not recover from what it refused: the next run gets a new instance.
        _RUNNERS.pop(str(fmu_path)).close()
    return run.key, readings


# ---------------------------------------------------------------- Dask

@contextlib.contextmanager
def dask_client(scheduler=None, n_workers=None):
    """A Dask client: of the cluster at ``scheduler``, or of a LocalCluster started here.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler, e.g. ``"tcp://10.0.0.5:8786"``; its
        workers must see the FMU file at the same path.
    n_workers : int, optional
        Worker processes of the LocalCluster (default: the CPU count), one
        thread each: the FMU instance is not thread-safe, and the stepping
        loop holds the GIL anyway.

    Yields
    ------
    distributed.Client
    """
    # Only when Dask is used: importing distributed takes a third of a second.
    from distributed import Client, LocalCluster

    from .sweep_plugin import CloseRunners

    if scheduler:
        with Client(scheduler) as client:
            client.register_plugin(CloseRunners())
            yield client
        return
    n_workers = n_workers or os.cpu_count() or 1
    # Loopback only and no dashboard. The scheduler's HTTP server (health,
    # metrics) still starts: on a free port, not 8787, which another cluster may hold.
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.register_plugin(CloseRunners())
        yield client


def execute(tasks, function, client=None, progress=False, **kwargs):
    """Yield ``function(task, **kwargs)`` for each task, in the order they finish.

    On ``client`` (Dask) the tasks run on its workers; with ``client=None``
    they run here, one after the other, on this process's cached runners.
    ``progress`` shows a tqdm bar on stderr.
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
        from distributed import as_completed

        futures = client.map(function, tasks, pure=False, **kwargs)
        try:
            # The client's own loop: with two clients in one process (the
            # benchmark's), as_completed would otherwise wait on the newest one's.
            for _, result in as_completed(futures, loop=client.loop, with_results=True):
                yield result
                bar.update()
        finally:
            client.cancel(futures)


# ---------------------------------------------------------------- specification

@dataclasses.dataclass
class Sweep:
    """A parsed sweep specification.

    Attributes
    ----------
    runs : list of Run
        Distinct runs, in specification order.
    varied : list of str
        The swept names (result columns), as the specification wrote them.
    heatmaps : list of dict
        ``{"reading", "x", "y"}`` per heat map to plot.
    """

    runs: list
    varied: list
    heatmaps: list


def load_spec(path, guid):
    """Parse and check the sweep specification in the TOML file ``path``.

    Raises
    ------
    ValueError
        Naming the bad key and what is allowed there.
    """
    spec = names.load_toml(path)
    try:
        return parse_spec(spec, guid)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def parse_spec(spec, guid):
    """:class:`Sweep` of a specification already read from TOML (a dict)."""
    _known_keys(spec, SPEC_TABLES, "top level")
    if ("grid" in spec) == ("random" in spec):
        raise ValueError("give exactly one of the tables [grid] (cartesian product) and [random] (sample)")
    fixed = _table(spec, "fixed")
    for name, value in fixed.items():
        _number(f"fixed.{name}", value)
    settings = _settings(_table(spec, "run"))
    points = _grid(_table(spec, "grid")) if "grid" in spec else _random(_table(spec, "random"))
    varied = list(points[0]) if points else []
    both = sorted(set(varied) & set(fixed))
    if both:
        raise ValueError(f"{', '.join(both)} both fixed and swept: give each name in one table")
    runs = {}
    for labels in points:
        try:
            run = make_run({**fixed, **labels}, settings, guid, labels)
        except ValueError as e:
            raise ValueError(f"run {labels}: {e}") from None
        runs.setdefault(run.key, run)  # a point given twice is one run
    return Sweep(list(runs.values()), varied, _heatmaps(spec.get("heatmap"), varied))


def _known_keys(table, allowed, where):
    unknown = [key for key in table if key not in allowed]
    if unknown:
        raise ValueError(f"unknown key {unknown[0]!r} in {where}; allowed: {', '.join(allowed)}")


def _table(spec, name):
    table = spec.get(name, {})
    if not isinstance(table, dict):
        raise ValueError(f"{name} must be a table ([{name}]), got {table!r}")
    return table


def _number(key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{key} = {value!r} is not allowed: it must be a finite number")
    return float(value)


def _settings(table):
    fields = [f.name for f in dataclasses.fields(RunSettings)]
    _known_keys(table, fields, "[run]")
    return RunSettings(**table)


def _check_name(key, name):
    """A sweepable name, or ValueError listing the allowed ones."""
    try:
        names.resolve({name: 0.0})
    except ValueError as e:
        raise ValueError(f"{key}: {e}") from None


def _grid(table):
    if not table:
        raise ValueError("[grid] is empty: give at least one NAME = [values]")
    axes = {}
    for name, value in table.items():
        key = f"grid.{name}"
        _check_name(key, name)
        axes[name] = _axis(key, value)
    return [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())]


def _axis(key, value):
    """Values of one grid axis: a list, or ``{start, stop, num[, log]}``."""
    if isinstance(value, list):
        if not value:
            raise ValueError(f"{key} is an empty list")
        return [_number(f"{key}[{i}]", v) for i, v in enumerate(value)]
    if isinstance(value, dict):
        _known_keys(value, ("start", "stop", "num", "log"), key)
        missing = [k for k in ("start", "stop", "num") if k not in value]
        if missing:
            raise ValueError(f"{key} needs {', '.join(missing)} (a range is {{start, stop, num[, log]}})")
        start, stop = _number(f"{key}.start", value["start"]), _number(f"{key}.stop", value["stop"])
        num = value["num"]
        _require(_is_int(num) and num >= 1, f"{key}.num", "an integer >= 1", num)
        if value.get("log", False):
            _require(start > 0 and stop > 0, f"{key}.start/stop", "> 0 for a log range", (start, stop))
            return np.geomspace(start, stop, num).tolist()
        return np.linspace(start, stop, num).tolist()
    raise ValueError(f"{key} = {value!r} is not allowed: it must be a list of numbers or "
                     "{start, stop, num[, log]}")


def _random(table):
    n, seed = table.get("n"), table.get("seed")
    _require(_is_int(n) and n >= 1, "random.n", "an integer >= 1 (the number of runs)", n)
    _require(_is_int(seed) and seed >= 0, "random.seed", "an integer >= 0 (required: samples are reproducible)",
             seed)
    ranges = {name: _range(f"random.{name}", name, value)
              for name, value in table.items() if name not in ("n", "seed")}
    if not ranges:
        raise ValueError("[random] names no parameter: give NAME = [low, high] or {low, high[, log]}")
    rng = np.random.default_rng(seed)
    columns = {name: (np.exp(rng.uniform(np.log(low), np.log(high), n)) if log else rng.uniform(low, high, n))
               for name, (low, high, log) in ranges.items()}
    return [{name: float(values[i]) for name, values in columns.items()} for i in range(n)]


def _range(key, name, value):
    """(low, high, log) of one sampled parameter: ``[low, high]`` or ``{low, high[, log]}``."""
    _check_name(key, name)
    if isinstance(value, list) and len(value) == 2:
        low, high, log = value[0], value[1], False
    elif isinstance(value, dict):
        _known_keys(value, ("low", "high", "log"), key)
        low, high, log = value.get("low"), value.get("high"), value.get("log", False)
    else:
        raise ValueError(f"{key} = {value!r} is not allowed: it must be [low, high] or {{low, high[, log]}}")
    low, high = _number(f"{key}.low", low), _number(f"{key}.high", high)
    _require(low <= high, f"{key}", "a range with low <= high", [low, high])
    _require(not log or low > 0, f"{key}.low", "> 0 for a log range", low)
    return low, high, bool(log)


def _heatmaps(tables, varied):
    if tables is None:
        # Without a request: the first harmonic over the first two swept names.
        return [{"reading": "amplitude", "x": varied[0], "y": varied[1]}] if len(varied) >= 2 else []
    if not isinstance(tables, list):
        raise ValueError("heatmap must be an array of tables ([[heatmap]] with reading, x, y)")
    for i, table in enumerate(tables):
        where = f"heatmap[{i}]"
        _known_keys(table, ("reading", "x", "y"), where)
        if table.get("reading") not in NUMERIC_READINGS:
            raise ValueError(f"{where}.reading = {table.get('reading')!r} is not allowed: it must be one of "
                             f"{', '.join(NUMERIC_READINGS)}")
        for axis in ("x", "y"):
            if table.get(axis) not in varied:
                raise ValueError(f"{where}.{axis} = {table.get(axis)!r} is not allowed: it must be a swept name "
                                 f"({', '.join(varied)})")
    return tables


# ---------------------------------------------------------------- results on disk

class ResultStore:
    """Results of a sweep in ``out_dir``: Parquet part files and a CSV, appended to.

    The part files (``parts/part-NNNNN.parquet``, each written whole and
    renamed into place) are the record of what has run; ``results.csv`` is
    rebuilt from them when the store opens, so that both always agree.
    """

    def __init__(self, out_dir, varied):
        self.out_dir = Path(out_dir)
        self.parts = self.out_dir / "parts"
        self.csv = self.out_dir / "results.csv"
        self.schema = pa.schema([("key", pa.string()), *((name, pa.float64()) for name in varied),
                                 *READINGS.items()])
        self.parts.mkdir(parents=True, exist_ok=True)
        existing = self.read()
        if existing.num_rows and not existing.schema.equals(self.schema):
            raise ValueError(f"{self.out_dir} holds results with the columns {', '.join(existing.schema.names)}, "
                             f"not those of this sweep ({', '.join(self.schema.names)}): use another --out")
        self.done = set(existing.column("key").to_pylist()) if existing.num_rows else set()
        self._n_parts = len(self._part_files())
        pacsv.write_csv(existing if existing.num_rows else self.schema.empty_table(), self.csv)

    def _part_files(self):
        return sorted(self.parts.glob("part-*.parquet"))

    def read(self):
        """All results so far as one pyarrow Table (empty with the schema if none)."""
        files = self._part_files()
        if not files:
            return self.schema.empty_table()
        return pa.concat_tables([pq.read_table(f) for f in files])

    def append(self, rows):
        """Write ``rows`` (dicts with every column) as one new part, then to the CSV."""
        if not rows:
            return
        table = pa.Table.from_pylist(rows, schema=self.schema)
        path = self.parts / f"part-{self._n_parts:05d}.parquet"
        hidden = path.with_name("." + path.name)  # not a part until renamed: readers skip dot files
        pq.write_table(table, hidden)
        os.replace(hidden, path)
        self._n_parts += 1
        with open(self.csv, "ab") as f:
            pacsv.write_csv(table, f, pacsv.WriteOptions(include_header=False))
        self.done.update(row["key"] for row in rows)


def run_sweep(sweep, fmu_path, store, client=None, progress=False, flush_every=50, flush_seconds=10.0):
    """Run the runs of ``sweep`` not yet in ``store``, appending results as they finish.

    Parameters
    ----------
    sweep : Sweep
    fmu_path : path-like
    store : ResultStore
        Where results go (``ResultStore(out_dir, sweep.varied)``).
    client : distributed.Client, optional
        Where to run (None: serially in this process).
    progress : bool
        Show a progress bar on stderr.
    flush_every : int
        Results kept in memory before they are written as a part.
    flush_seconds : float
        Longest time, s, a finished result waits before it is written.

    Returns
    -------
    dict
        ``executed`` (runs done now), ``skipped`` (already in out_dir), ``failed``.
    """
    todo = [run for run in sweep.runs if run.key not in store.done]
    by_key = {run.key: run for run in todo}
    pending, failed, last_write = [], 0, time.monotonic()
    try:
        for key, readings in execute(todo, run_task, client, progress, fmu_path=str(fmu_path)):
            pending.append({"key": key, **by_key[key].labels, **readings})
            failed += bool(readings["error"])
            if len(pending) >= flush_every or time.monotonic() - last_write > flush_seconds:
                store.append(pending)
                pending, last_write = [], time.monotonic()
    finally:
        # Also on an interruption: what finished is kept and not run again.
        store.append(pending)
    return {"executed": len(todo), "skipped": len(sweep.runs) - len(todo), "failed": failed}


# ---------------------------------------------------------------- plots

def heatmap(table, reading, x, y, path):
    """Heat map PNG of ``reading`` over the swept names ``x`` and ``y``.

    Each cell is the mean over the runs that fall in it (over the other swept
    names, or the samples of a random sweep): cells are the distinct values
    when there are at most 40 of each (a grid), else 20 equal bins per axis.
    """
    from matplotlib.figure import Figure  # no pyplot: no display or backend needed

    data = {name: np.asarray(table.column(name).to_pylist(), dtype=float) for name in (x, y, reading)}
    keep = np.isfinite(data[reading])
    (x_edges, x_index), (y_edges, y_index) = (_cells(data[name][keep]) for name in (x, y))
    total = np.zeros((len(y_edges) - 1, len(x_edges) - 1))
    count = np.zeros_like(total)
    np.add.at(total, (y_index, x_index), data[reading][keep])
    np.add.at(count, (y_index, x_index), 1.0)
    with np.errstate(invalid="ignore"):
        mean = total / count
    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(mean), shading="flat", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=reading)
    others = [name for name in table.column_names if name not in ("key", x, y, *READINGS)]
    ax.set(xlabel=x, ylabel=y, title=f"{reading}" + (f" (mean over {', '.join(others)})" if others else ""))
    fig.savefig(path, dpi=100)


def _cells(values):
    """(cell edges, cell index of each value) of one heat-map axis."""
    centres = np.unique(values)
    if len(centres) > 40:
        edges = np.linspace(values.min(), values.max(), 21)
        return edges, np.clip(np.searchsorted(edges, values, side="right") - 1, 0, 19)
    if len(centres) == 1:
        half = 0.5 * max(abs(centres[0]), 1.0)
        return np.array([centres[0] - half, centres[0] + half]), np.zeros(len(values), dtype=int)
    middle = 0.5 * (centres[1:] + centres[:-1])
    edges = np.concatenate([[2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]])
    return edges, np.searchsorted(centres, values)


# ---------------------------------------------------------------- command line

def float_list(text):
    """argparse type: ``"1,2.5,4"`` -> [1.0, 2.5, 4.0]."""
    try:
        values = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(map(math.isfinite, values)):
        raise argparse.ArgumentTypeError(f"expected finite comma-separated numbers, got {text!r}")
    return values


def add_model_options(parser):
    """``--params FILE.toml`` and ``--set NAME=VALUE``: the model's values, FMU or Table 1 names."""
    parser.add_argument("--params", metavar="FILE.toml", help="parameter values ([parameters] table or top level)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter value (FMU or Table 1 name; repeatable; overrides --params)")


def model_values(args):
    """``{name: value}`` from ``--params`` then ``--set`` (names checked later by :func:`make_run`)."""
    values = names.load_toml(args.params) if args.params else {}
    values.update(names.parse_assignments(args.set))
    return values


def add_run_options(parser, periods_help):
    """The :class:`RunSettings` options, defaults from the class."""
    default = RunSettings()
    parser.add_argument("--t-transient", type=float, default=default.t_transient, metavar="S",
                        help=f"transient left out, s, rounded up to whole forcing periods "
                             f"(default {default.t_transient:g})")
    parser.add_argument("--periods", type=int, default=default.periods, metavar="N",
                        help=f"{periods_help} (default {default.periods})")
    parser.add_argument("--steps-per-period", type=int, default=default.steps_per_period, metavar="N",
                        help=f"communication steps per forcing period (default {default.steps_per_period})")


def run_settings(args):
    """:class:`RunSettings` of the options of :func:`add_run_options`."""
    return RunSettings(t_transient=args.t_transient, periods=args.periods, steps_per_period=args.steps_per_period)


def add_study_options(parser, periods_help):
    """The options every study command shares: model values, run settings, FMU and Dask."""
    from .cli import add_fmu_option

    add_model_options(parser)
    add_run_options(parser, periods_help)
    add_fmu_option(parser)
    add_dask_options(parser)


def add_dask_options(parser):
    """``--workers``, ``--scheduler`` and ``--no-progress``, shared by the commands that run on Dask."""
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the local Dask cluster (default: CPU count; 0: no Dask, "
                             "run serially in this process)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="use this running Dask scheduler instead of a local cluster (its workers must "
                             "see the FMU at the same path)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


@contextlib.contextmanager
def client_from_args(args):
    """The Dask client the options ask for, or None for a serial run (``--workers 0``)."""
    if args.workers is not None and args.workers < 0:
        from .cli import UsageError
        raise UsageError(f"--workers must be >= 0, got {args.workers}")
    if args.workers == 0 and not args.scheduler:
        yield None
        return
    with dask_client(args.scheduler, args.workers) as client:
        yield client


def register(subparsers):
    from .cli import add_fmu_option

    parser = subparsers.add_parser(
        "sweep", help="run a grid or random sample of simulations on Dask and tabulate their readings",
        description="Run the sweep of SPEC.toml (a [grid] or [random] sample over FMU / Table 1 parameters "
                    "and the excitation, [fixed] values, [run] settings, [[heatmap]] plots) on Dask; append "
                    "the readings to DIR/parts/*.parquet and DIR/results.csv; started again on the same DIR "
                    "it runs only what is missing.")
    parser.add_argument("spec", metavar="SPEC.toml", help="the sweep specification")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory of results and plots")
    add_fmu_option(parser)
    add_dask_options(parser)
    parser.set_defaults(func=main)


def main(args):
    from .cli import fmu_path

    path = fmu_path(args.fmu)
    sweep = load_spec(args.spec, fmu_guid(path))
    out = Path(args.out)
    store = ResultStore(out, sweep.varied)
    with client_from_args(args) as client:
        summary = run_sweep(sweep, path, store, client, progress=not args.no_progress)
    table = store.read()
    for plot in sweep.heatmaps:
        heatmap(table, plot["reading"], plot["x"], plot["y"], out / f"heatmap_{plot['reading']}_{plot['x']}_"
                f"{plot['y']}.png")
    print(f"{summary['executed']} runs done, {summary['skipped']} already in {out}, {summary['failed']} failed; "
          f"{table.num_rows} results in {out / 'results.csv'}")
    return 0
