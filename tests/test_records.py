"""phaseplane.records: CSV records in fmpy's format, read back bit for bit; bad files named."""

import numpy as np
import pytest
from fmpy.util import read_csv

from phaseplane.records import read_record, write_record


def test_record_csv_is_fmpy_format(tmp_path):
    record = {"time": np.array([0.0, 0.1, 0.2]), "alpha": np.array([1 / 3, -2e-17, 5.0]),
              "stuck": np.array([True, False, True])}
    write_record(tmp_path / "r.csv", record)
    assert (tmp_path / "r.csv").read_text().splitlines()[0] == '"time","alpha","stuck"'
    by_fmpy = read_csv(tmp_path / "r.csv")
    ours = read_record(tmp_path / "r.csv", ["time", "stuck", "alpha"])
    assert list(ours) == ["time", "stuck", "alpha"]
    for name in record:
        assert np.array_equal(by_fmpy[name], record[name].astype(float))  # bit for bit
        assert np.array_equal(ours[name], record[name].astype(float))


def test_read_record_errors(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("t,M\n0,1\n1,2\n")
    with pytest.raises(ValueError, match=r"no column 'alpha'; the columns are 't', 'M'"):
        read_record(path, ["t", "M", "alpha"])
    path.write_text("t,M\n0,1\n2,2\n1,0\n")
    with pytest.raises(ValueError, match=r"not strictly increasing at data row 3 \(1.0 after 2.0\)"):
        read_record(path)


def test_fixed_decimals_round_and_drop_trailing_zeros(tmp_path):
    record = {"time": np.array([0.0, 0.01, 10.0]), "alpha": np.array([0.0123456789012, -1e-13, 2.5])}
    write_record(tmp_path / "r.csv", record, decimals=10)
    rows = (tmp_path / "r.csv").read_text().splitlines()[1:]
    assert rows == ["0,0.0123456789", "0.01,0", "10,2.5"]
    assert np.max(np.abs(read_record(tmp_path / "r.csv")["alpha"] - record["alpha"])) <= 5e-11
