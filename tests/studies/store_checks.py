"""Checks of a sweep's result directory shared by the sweep tests: what a user reading it would find."""

import math

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq


def same(a, b):
    """Equal, a missing value (NaN, null, an empty string) equal to any other: a CSV cannot tell them apart."""
    return a == b or (_missing(a) and _missing(b))


def _missing(value):
    return value is None or value == "" or (isinstance(value, float) and math.isnan(value))


def stored_rows(out):
    """``{key: row}`` of the result directory ``out``, after checking that its Parquet parts and
    ``results.csv`` hold the same runs, each once, with the same values."""
    parts = pq.read_table(out / "parts").to_pylist()  # every part file, as a reader of the directory sees it
    csv = pacsv.read_csv(out / "results.csv", convert_options=pacsv.ConvertOptions(
        column_types={"key": pa.string(), "map_classification": pa.string(), "error": pa.string()})).to_pylist()
    for rows, where in ((parts, "parts"), (csv, "results.csv")):
        keys = [row["key"] for row in rows]
        assert len(keys) == len(set(keys)), f"a run twice in {where}"
    by_key = {row["key"]: row for row in parts}
    assert {row["key"] for row in csv} == by_key.keys()
    for row in csv:
        assert all(same(value, by_key[row["key"]][name]) for name, value in row.items()), row
    return by_key


def same_readings(rows, expected):
    """Whether ``rows`` and ``expected`` (``{key: row}``) hold the same runs with the same values."""
    return rows.keys() == expected.keys() and all(
        same(value, rows[key][name]) for key, row in expected.items() for name, value in row.items())
