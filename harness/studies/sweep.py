"""Parameter sweeps of the FMU on Dask, resumable: the specification, the result store, the run.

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

Each run gives the scalar readings of :func:`phaseplane.analysis.readings.analyze` plus
the largest |alpha| and the fraction of time stuck, over the steady periods.
Runs execute on Dask workers (by default a :class:`distributed.LocalCluster`
of worker processes started here), each worker reusing one FMU instance.
Results are appended to ``DIR/parts/*.parquet`` and ``DIR/results.csv`` as
they arrive; a run is identified by a hash of everything that defines it, so
a sweep started again on the same ``DIR`` runs only what is missing.
"""

import contextlib
import dataclasses
import itertools
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from .. import parameters as names
from ..fmi.default_fmu import resolve_fmu
from .runs import NUMERIC_READINGS, READINGS, execute, fmu_guid, make_run, run_task, study_client
from .settings import MAX_RUNS, RunSettings, is_int, require

SPEC_TABLES = ("fixed", "grid", "random", "run", "heatmap")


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


def load_spec(path, guid, force=False):
    """Parse and check the sweep specification in the TOML file ``path`` (``force``: see :func:`parse_spec`).

    Raises
    ------
    ValueError
        Naming the bad key and what is allowed there.
    """
    spec = names.load_toml(path)
    try:
        return parse_spec(spec, guid, force)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def parse_spec(spec, guid, force=False):
    """:class:`Sweep` of a specification already read from TOML (a dict).

    More than :data:`~phaseplane.studies.settings.MAX_RUNS` runs are refused
    unless ``force``; a run of more than
    :data:`~phaseplane.studies.settings.MAX_RUN_STEPS` steps always is.
    """
    _known_keys(spec, SPEC_TABLES, "top level")
    if ("grid" in spec) == ("random" in spec):
        raise ValueError("give exactly one of the tables [grid] (cartesian product) and [random] (sample)")
    fixed = _table(spec, "fixed")
    for name, value in fixed.items():
        _number(f"fixed.{name}", value)
    settings = _settings(_table(spec, "run"))
    limit = math.inf if force else MAX_RUNS
    points = _grid(_table(spec, "grid"), limit) if "grid" in spec else _random(_table(spec, "random"), limit)
    varied = list(points[0]) if points else []
    both = sorted(set(varied) & set(fixed))
    if both:
        raise ValueError(f"{', '.join(both)} both fixed and swept: give each name in one table")
    runs = {}
    for labels in points:
        try:
            run = make_run({**fixed, **labels}, settings, guid, labels)
            settings.timing(run.parameters["omega"])  # its size, before anything is run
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


def _grid(table, limit):
    if not table:
        raise ValueError("[grid] is empty: give at least one NAME = [values]")
    axes = {}
    for name, value in table.items():
        key = f"grid.{name}"
        _check_name(key, name)
        axes[name] = _axis(key, value, limit)
    _require_runs(math.prod(map(len, axes.values())), limit, "[grid] is the product of "
                  + " x ".join(f"{name} {len(values)}" for name, values in axes.items()))
    return [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())]


def _require_runs(n, limit, what):
    """ValueError unless a sweep of ``n`` runs is within ``limit`` (MAX_RUNS, or inf when forced)."""
    if n > limit:
        raise ValueError(f"{what}: {n} runs, more than the {MAX_RUNS} a sweep runs unless forced "
                         "(--force, or force=True)")


def _axis(key, value, limit):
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
        require(is_int(num) and num >= 1, f"{key}.num", "an integer >= 1", num)
        _require_runs(num, limit, f"{key}.num = {num}")
        if value.get("log", False):
            require(start > 0 and stop > 0, f"{key}.start/stop", "> 0 for a log range", (start, stop))
            return np.geomspace(start, stop, num).tolist()
        return np.linspace(start, stop, num).tolist()
    raise ValueError(f"{key} = {value!r} is not allowed: it must be a list of numbers or "
                     "{start, stop, num[, log]}")


def _random(table, limit):
    n, seed = table.get("n"), table.get("seed")
    require(is_int(n) and n >= 1, "random.n", "an integer >= 1 (the number of runs)", n)
    _require_runs(n, limit, f"random.n = {n}")
    require(is_int(seed) and seed >= 0, "random.seed", "an integer >= 0 (required: samples are reproducible)",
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
    require(low <= high, f"{key}", "a range with low <= high", [low, high])
    require(not log or low > 0, f"{key}.low", "> 0 for a log range", low)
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


def sweep(spec, out=None, *, fmu=None, workers=None, scheduler=None, client=None, progress=False,
          force=False) -> pa.Table:
    """Run a sweep and return all its results.

    Parameters
    ----------
    spec : str, path-like or dict
        The specification: a TOML file, or the same tables as a dict
        (``{"grid": {"Luz": [0, 0.01]}, "fixed": {...}, "run": {...}}``).
    out : str or path-like, optional
        Directory of the result store (``parts/*.parquet`` and
        ``results.csv``). Started again on the same ``out``, the sweep runs
        only what is missing there. Default: a temporary directory, deleted
        on return.
    fmu, workers, scheduler, client, progress
        The FMU and where to run, as for :func:`phaseplane.frequency_response`.
    force : bool
        Run more than :data:`~phaseplane.studies.settings.MAX_RUNS` runs.

    Returns
    -------
    pyarrow.Table
        One row per run: ``key``, the swept names, and the readings of
        :data:`phaseplane.studies.runs.READINGS` (``.to_pandas()`` gives a
        DataFrame).
    """
    path = resolve_fmu(fmu)
    guid = fmu_guid(path)
    plan = parse_spec(spec, guid, force) if isinstance(spec, dict) else load_spec(spec, guid, force)
    with tempfile.TemporaryDirectory(prefix="phaseplane_sweep_") if out is None else contextlib.nullcontext(out) \
            as directory:
        store = ResultStore(directory, plan.varied)
        with study_client(workers, scheduler, client) as client:
            run_sweep(plan, path, store, client, progress)
        return store.read()
