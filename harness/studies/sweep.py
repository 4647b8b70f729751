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
they arrive (:class:`ResultStore`); a run is identified by a hash of
everything that defines it, so a sweep started again on the same ``DIR``
runs only what is missing, and a run the FMU refuses is recorded with its
message (``retry_failed`` runs it again).
"""

import contextlib
import dataclasses
import fcntl
import itertools
import logging
import math
import os
import secrets
import socket
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from .._validate import finite, is_int, require
from ..errors import StoreInUse
from ..fmi.default_fmu import resolve_fmu
from ..parameters import load_toml, resolve
from .runners import fmu_guid
from .runs import NUMERIC_READINGS, READINGS, execute, make_run, run_lost, run_task, study_client, task_fmu
from .settings import MAX_RUNS, RunSettings

SPEC_TABLES = ("fixed", "grid", "random", "run", "heatmap")

_log = logging.getLogger(__name__)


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
    spec = load_toml(path)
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
        finite(value, f"fixed.{name}")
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


def _settings(table):
    fields = [f.name for f in dataclasses.fields(RunSettings)]
    _known_keys(table, fields, "[run]")
    return RunSettings(**table)


def _check_name(key, name):
    """A sweepable name, or ValueError listing the allowed ones."""
    try:
        resolve({name: 0.0})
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
        return [finite(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        _known_keys(value, ("start", "stop", "num", "log"), key)
        missing = [k for k in ("start", "stop", "num") if k not in value]
        if missing:
            raise ValueError(f"{key} needs {', '.join(missing)} (a range is {{start, stop, num[, log]}})")
        start, stop = finite(value["start"], f"{key}.start"), finite(value["stop"], f"{key}.stop")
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
    low, high = finite(low, f"{key}.low"), finite(high, f"{key}.high")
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
    """Results of a sweep in ``out_dir``: Parquet part files and a CSV equal to them.

    ``parts/part-<writer>-<sequence>.parquet``
        The record of what has run. Each writing session has a writer id of
        its own (start time and random bits), so that no two parts can have
        the same name. A part is written under a hidden name, flushed to
        disk and renamed into place: it is there whole or not at all. A part
        that cannot be read all the same (cut by a crash of the machine, a
        copy or a full disk; its page checksums catch changed bytes) is
        moved to ``corrupt/`` when the store is next opened for writing, and
        its runs are run again: it is never read as a result.
    ``results.csv``
        The same rows, one per run, in the order of the swept values; rows
        are appended as parts are written, and the file is rewritten whole
        (atomically) when a row is replaced and when a session ends.
    ``.lock``
        Held (``flock``) by the one process writing here: a second sweep on
        the same directory is refused (:class:`StoreInUse`).

    A run may have several rows in the parts (a failure, then its retry):
    the one that counts is a successful row if there is one, else the
    latest. Sessions that leave such rows, or many parts, merge the parts
    into one at their end.

    Parameters
    ----------
    out_dir : path-like
    varied : list of str
        The swept names: the columns between ``key`` and the readings.
    """

    MAX_PARTS = 64  # more at the end of a session: merged into one

    def __init__(self, out_dir, varied):
        self.out_dir = Path(out_dir)
        self.parts = self.out_dir / "parts"
        self.csv = self.out_dir / "results.csv"
        self.varied = list(varied)
        self.schema = pa.schema([("key", pa.string()), *((name, pa.float64()) for name in varied),
                                 *READINGS.items()])
        self.parts.mkdir(parents=True, exist_ok=True)
        self.set_aside = []  # parts found unreadable and moved to corrupt/
        self._lock = None  # the open lock file while this process writes

    def read(self):
        """All results so far, one row per run, as one pyarrow Table in the order of the swept values."""
        return _in_order(_one_row_per_run(self._scan()[0]), self.varied)

    def keys(self):
        """(keys of the runs done, keys of the runs that failed), from the parts (as read on opening for writing)."""
        table = self._table if self._lock is not None else _one_row_per_run(self._scan()[0])
        keys = np.asarray(table.column("key").to_pylist(), dtype=object)
        failed = _failed(table)
        return set(keys[~failed]), set(keys[failed])

    @contextlib.contextmanager
    def writing(self):
        """Hold the store for writing: the lock, corrupt parts set aside, the CSV rebuilt; on leaving,
        the parts merged if need be and the CSV rewritten. Re-entrant within this object.

        Raises
        ------
        StoreInUse
            If another process holds it.
        """
        if self._lock is not None:
            yield self
            return
        lock = _lock(self.out_dir / ".lock")
        try:
            self._open()
            self._lock = lock
            try:
                yield self
            finally:
                self._finish()
        finally:
            self._lock = None
            lock.close()  # releases the flock

    def _open(self):
        self._writer, self._sequence = f"{time.time_ns():016x}-{secrets.token_hex(4)}", 0
        for stale in self.parts.glob(".part-*"):
            stale.unlink()  # a hidden part a killed writer left: never renamed, so never a result
        rows, corrupt = self._scan()
        for path in corrupt:
            aside = self.out_dir / "corrupt" / path.name
            aside.parent.mkdir(exist_ok=True)
            os.replace(path, aside)
            self.set_aside.append(aside)
            _log.warning("%s cannot be read (cut mid-write?): moved to %s, its runs will be run again", path, aside)
        self._rows_in_parts, self._table = rows.num_rows, _one_row_per_run(rows)
        self._write_csv()

    def _finish(self):
        if self._rows_in_parts > self._table.num_rows or len(self._part_files()) > self.MAX_PARTS:
            old = self._part_files()
            self._write_part(self._table)
            for path in old:
                path.unlink()  # only after the merged part is in place: a crash leaves duplicates, not gaps
            self._rows_in_parts = self._table.num_rows
        self._write_csv()

    def _part_files(self):
        return sorted(self.parts.glob("part-*.parquet"))

    def _scan(self):
        """(every row of the readable parts, oldest part first; the unreadable parts)."""
        tables, corrupt = [], []
        for path in self._part_files():
            try:
                table = pq.read_table(path, page_checksum_verification=True)
            except (pa.ArrowException, OSError):
                corrupt.append(path)
                continue
            if not table.schema.equals(self.schema):
                raise ValueError(f"{self.out_dir} holds results with the columns {', '.join(table.schema.names)}, "
                                 f"not those of this sweep ({', '.join(self.schema.names)}): use another --out")
            tables.append(table)
        return (pa.concat_tables(tables) if tables else self.schema.empty_table()), corrupt

    def append(self, rows):
        """Write ``rows`` (dicts with every column) as one new part, then to the CSV; inside :meth:`writing`."""
        if not rows:
            return
        if self._lock is None:
            raise RuntimeError("ResultStore.append outside `with store.writing():`")
        table = pa.Table.from_pylist(rows, schema=self.schema)
        self._write_part(table)
        replaces = not set(table.column("key").to_pylist()).isdisjoint(self._table.column("key").to_pylist())
        self._table = _one_row_per_run(pa.concat_tables([self._table, table]))
        self._rows_in_parts += table.num_rows
        if replaces:
            self._write_csv()
        else:
            with open(self.csv, "ab") as f:
                pacsv.write_csv(table, f, pacsv.WriteOptions(include_header=False))

    def _write_part(self, table):
        path = self.parts / f"part-{self._writer}-{self._sequence:06d}.parquet"
        hidden = path.with_name(f".{path.name}.partial")  # not a part until renamed: readers skip dot files
        pq.write_table(table, hidden, write_page_checksum=True)
        with open(hidden, "rb") as f:
            os.fsync(f.fileno())  # on disk before it has its name
        os.replace(hidden, path)
        self._sequence += 1

    def _write_csv(self):
        hidden = self.out_dir / ".results.csv.partial"
        pacsv.write_csv(_in_order(self._table, self.varied), hidden)
        os.replace(hidden, self.csv)


def _lock(path):
    """The open file ``path``, exclusively flock-ed by this process; StoreInUse if another holds it."""
    lock = open(path, "a+")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.seek(0)
        holder = lock.read().strip() or "another process"
        lock.close()
        raise StoreInUse(f"{path.parent} is being written by another sweep ({holder}): wait for it to finish, "
                         "or give another --out") from None
    except OSError as e:
        lock.close()
        raise OSError(f"cannot lock {path}: {e.strerror} (the result directory must allow file locks)") from None
    lock.truncate(0)
    lock.write(f"pid {os.getpid()} on {socket.gethostname()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
    lock.flush()
    return lock


def _one_row_per_run(table):
    """The row that counts for each key: a successful one if any, else the latest (rows oldest first)."""
    if not table.num_rows:
        return table
    keys = np.asarray(table.column("key").to_pylist(), dtype=object)
    preference = np.lexsort((np.arange(table.num_rows), ~_failed(table)))[::-1]  # successes first, newest first
    _, first = np.unique(keys[preference], return_index=True)
    return table.take(np.sort(preference[first]))


def _failed(table):
    """Boolean array: which rows are failed runs (a message in ``error``)."""
    return pc.not_equal(pc.fill_null(table.column("error"), ""), "").to_numpy(zero_copy_only=False)


def _in_order(table, varied):
    """``table`` sorted by the swept values, then by key: the same rows give the same bytes."""
    return table.sort_by([(name, "ascending") for name in [*varied, "key"]])


def run_sweep(sweep, fmu_path, store, client=None, progress=False, retry_failed=False, flush_every=50,
              flush_seconds=10.0):
    """Run the runs of ``sweep`` not yet in ``store``, appending results as they finish.

    Parameters
    ----------
    sweep : Sweep
    fmu_path : path-like
        The FMU, on this machine: on Dask its bytes are sent to the workers.
    store : ResultStore
        Where results go (``ResultStore(out_dir, sweep.varied)``); held
        (:meth:`ResultStore.writing`) for the whole run.
    client : distributed.Client, optional
        Where to run (None: serially in this process).
    progress : bool
        Show a progress bar on stderr.
    retry_failed : bool
        Run again the runs the store holds as failed (by default they count
        as done: the same run fails the same way).
    flush_every : int
        Results kept in memory before they are written as a part.
    flush_seconds : float
        Longest time, s, a finished result waits before it is written.

    Returns
    -------
    dict
        ``executed`` (runs done now), ``skipped`` (already in the store),
        ``failed`` (of those executed: the FMU refused a step, or the run
        killed its workers; the message is in the ``error`` column).

    Raises
    ------
    StoreInUse
        If another sweep is writing to the store.
    """
    with store.writing():
        done, failed_before = store.keys()
        skip = done if retry_failed else done | failed_before
        by_key = {run.key: run for run in sweep.runs if run.key not in skip}
        todo = list(by_key.values())
        pending, failed, last_write = [], 0, time.monotonic()
        try:
            fmu = task_fmu(fmu_path, client) if todo else None
            for key, readings in execute(todo, run_task, client, progress, lost=run_lost, fmu=fmu):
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
          retry_failed=False, force=False) -> pa.Table:
    """Run a sweep and return all its results.

    Parameters
    ----------
    spec : str, path-like or dict
        The specification: a TOML file, or the same tables as a dict
        (``{"grid": {"Luz": [0, 0.01]}, "fixed": {...}, "run": {...}}``).
    out : str or path-like, optional
        Directory of the result store (``parts/*.parquet`` and
        ``results.csv``; see :class:`ResultStore`). Started again on the same
        ``out``, the sweep runs only what is missing there; a second sweep
        on an ``out`` in use is refused (:class:`StoreInUse`). Default: a
        temporary directory, deleted on return.
    fmu, workers, scheduler, client, progress
        The FMU and where to run, as for :func:`phaseplane.frequency_response`.
    retry_failed : bool
        Run again the runs that failed before in ``out``.
    force : bool
        Run more than :data:`~phaseplane.studies.settings.MAX_RUNS` runs.

    Returns
    -------
    pyarrow.Table
        One row per run, in the order of the swept values: ``key``, the
        swept names, and the readings of
        :data:`phaseplane.studies.runs.READINGS` (``error`` empty, or why the
        run failed). ``.to_pandas()`` gives a DataFrame.
    """
    path = resolve_fmu(fmu)
    guid = fmu_guid(path)
    plan = parse_spec(spec, guid, force) if isinstance(spec, dict) else load_spec(spec, guid, force)
    with tempfile.TemporaryDirectory(prefix="phaseplane_sweep_") if out is None else contextlib.nullcontext(out) \
            as directory:
        store = ResultStore(directory, plan.varied)
        # The store first: a second sweep on the same out is refused before a cluster starts.
        with store.writing(), study_client(workers, scheduler, client) as client:
            run_sweep(plan, path, store, client, progress, retry_failed)
        return store.read()
