"""A corrupt or truncated FMU file gets one clear line from the driver, exit code 2 from the CLI."""

import zipfile
from pathlib import Path

import pytest

from phaseplane import cli
from phaseplane.fmi.driver import FmuFileError, FmuRunner

REFERENCE = Path(__file__).parents[1] / "reference"


def _rezip(fmu_path, target, change):
    """A copy of the FMU with each entry's bytes passed through ``change(name, data)`` (None drops it)."""
    with zipfile.ZipFile(fmu_path) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            data = change(info.filename, zin.read(info))
            if data is not None:
                zout.writestr(info, data)


def _binary_truncated(name, data):
    return data[: len(data) // 2] if name == "binaries/linux64/SteeringPendulum.so" else data


def _binary_garbled(name, data):
    # Not a truncated ELF: dlopen maps that beyond the end of the file and
    # the host dies of SIGBUS before any error can be raised.
    return b"\0" * len(data) if name == "binaries/linux64/SteeringPendulum.so" else data


CORRUPTIONS = {
    "truncated": lambda src, dst: dst.write_bytes(src.read_bytes()[: src.stat().st_size // 2]),
    "empty": lambda src, dst: dst.write_bytes(b""),
    "not a zip": lambda src, dst: dst.write_bytes(b"this is not an FMU\n" * 100),
    "no modelDescription": lambda src, dst: _rezip(src, dst, lambda n, d: None if n == "modelDescription.xml" else d),
    "broken modelDescription": lambda src, dst: _rezip(
        src, dst, lambda n, d: d[:200] if n == "modelDescription.xml" else d),
    "garbled binary": lambda src, dst: _rezip(src, dst, _binary_garbled),
    "truncated binary": lambda src, dst: _rezip(src, dst, _binary_truncated),
}


@pytest.fixture(params=CORRUPTIONS)
def corrupt_fmu(request, fmu_path, tmp_path):
    target = tmp_path / "SteeringPendulum.fmu"
    CORRUPTIONS[request.param](Path(fmu_path), target)
    return target


def test_the_runner_raises_one_line_naming_the_file(corrupt_fmu):
    with pytest.raises(FmuFileError) as caught:
        FmuRunner(corrupt_fmu)
    message = str(caught.value)
    assert message.startswith(f"cannot load FMU {corrupt_fmu}: ") and "\n" not in message


def test_a_truncated_binary_is_named_before_dlopen_can_crash(fmu_path, tmp_path):
    target = tmp_path / "SteeringPendulum.fmu"
    CORRUPTIONS["truncated binary"](Path(fmu_path), target)
    with pytest.raises(FmuFileError, match=r"SteeringPendulum\.so is truncated \(\d+ bytes, its headers need \d+\)"):
        FmuRunner(target)


def test_the_cli_exits_2_with_one_line(corrupt_fmu, capsys):
    code = cli.main(["regress", "--fmu", str(corrupt_fmu), "--reference", str(REFERENCE)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("phaseplane: error: ") and err.count("\n") == 1 and "cannot load FMU" in err
