"""Every error of the phaseplane command is one line on stderr and exit code 2, whatever raised it."""

import pytest

from phaseplane import cli
from phaseplane.cli import regress as regress_command


@pytest.mark.parametrize("error, words", [
    (MemoryError(), ["out of memory"]),
    (ZeroDivisionError("float division by zero"), ["internal error, ZeroDivisionError: float division by zero"]),
    (ValueError("first line\nsecond line"), ["first line"]),
])
def test_an_error_escaping_a_command_is_one_line(monkeypatch, capsys, error, words):
    def fail(args):
        raise error
    monkeypatch.setattr(regress_command, "_regress", fail)  # any command: regress
    assert cli.main(["regress", "--reference", "."]) == 2
    err = capsys.readouterr().err
    assert err.startswith("phaseplane: error: ") and err.count("\n") == 1, err
    assert all(word in err for word in words) and "second line" not in err


@pytest.mark.parametrize("argv, words", [
    (["nosuch"], ["invalid choice: 'nosuch'", "see phaseplane --help"]),
    (["regress"], ["phaseplane regress: error:", "--reference", "see phaseplane regress --help"]),
    (["sweep", "spec.toml", "--out", "x", "--workers", "two"], ["invalid int value: 'two'"]),
])
def test_argument_errors_are_one_line(capsys, argv, words):
    with pytest.raises(SystemExit) as done:
        cli.main(argv)
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and all(word in err for word in words), err
