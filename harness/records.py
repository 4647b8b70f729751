"""Records on disk: CSV files of equally long columns, time first.

The format is fmpy's (``fmpy.util.write_csv``): a header of quoted names,
``"time"`` first, one row per sample. :func:`read_record` also reads any
comma-separated table with a header line, as measured records come.
"""

import warnings

import numpy as np


def write_record(path, record, decimals=None):
    """Write a record (dict of equally long 1-D arrays) in fmpy's CSV format.

    Every column is written as float, Booleans as 0.0/1.0 (fmpy's reader
    parses floats only): with the shortest repr that round-trips, or rounded
    to ``decimals`` decimal places (trailing zeros dropped), for files whose
    bytes must not depend on the last bits of a result.

    Parameters
    ----------
    path : str or path-like
        The CSV file, written over.
    record : dict of array_like
        Column name -> values, in the order of the columns (``time`` first,
        as fmpy writes it).
    decimals : int, optional
        Decimal places to round to (default: the shortest repr).
    """
    write_records({path: record}, decimals)


def write_records(records, decimals=None):
    """Write several records (``{path: record}``) as :func:`write_record` does; a column they share (the
    same array object, as a noisy copy shares all but ``alpha`` with its record) is formatted once."""
    text = repr if decimals is None else (lambda x: _fixed(x, decimals))
    formatted = {}  # id of a column array -> its values as text
    for path, record in records.items():
        columns = []
        for values in record.values():
            if id(values) not in formatted:
                formatted[id(values)] = list(map(text, np.asarray(values, dtype=float).tolist()))
            columns.append(formatted[id(values)])
        with open(path, "w") as f:
            f.write(",".join(f'"{name}"' for name in record) + "\n")
            f.writelines(",".join(row) + "\n" for row in zip(*columns))


def _fixed(x, decimals):
    """``x`` rounded to ``decimals`` places, without trailing zeros; -0 written as 0."""
    text = f"{x:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def read_record(path, columns=None):
    """Read chosen columns of a CSV record (fmpy's format, or any comma-separated table with a header).

    Parameters
    ----------
    path : str or path-like
        The CSV file; its first line names the columns (quoted or not).
    columns : sequence of str, optional
        The columns to read, the first being time (default: all, as in the file).

    Returns
    -------
    dict of numpy.ndarray
        Column name -> float samples, in the order of ``columns``.

    Raises
    ------
    ValueError
        For an empty file, a missing column (the message lists those
        present), a value that is not a number, fewer than 2 rows, or a time
        column that is not strictly increasing (the message gives the row).
    OSError
        If the file cannot be read.
    """
    with open(path) as f:
        header = [name.strip().strip('"') for name in f.readline().rstrip("\n").split(",")]
    if header == [""]:
        raise ValueError(f"{path}: empty file (a record needs a header line of column names)")
    columns = list(header if columns is None else columns)
    missing = [name for name in columns if name not in header]
    if missing:
        raise ValueError(f"{path}: no column {', '.join(map(repr, missing))}; "
                         f"the columns are {', '.join(map(repr, header))}")
    try:
        with warnings.catch_warnings():  # an empty table is refused below, in one line
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2,
                              usecols=[header.index(name) for name in columns])
    except ValueError as e:
        raise ValueError(f"{path}: a missing or non-numeric value ({e})") from None
    if data.shape[0] < 2:
        raise ValueError(f"{path}: needs at least 2 rows of data, has {data.shape[0]}")
    record = {name: data[:, j] for j, name in enumerate(columns)}
    t = record[columns[0]]
    bad = np.flatnonzero(~(np.diff(t) > 0))
    if bad.size:
        row = bad[0] + 2  # the row of the offending value, counting data rows from 1
        raise ValueError(f"{path}: time column {columns[0]!r} is not strictly increasing at data row {row} "
                         f"({float(t[bad[0] + 1])!r} after {float(t[bad[0]])!r})")
    return record
