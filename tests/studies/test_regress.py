"""``phaseplane regress`` on the committed references in tests/reference."""

import filecmp
import shutil
import zipfile
from pathlib import Path

import pytest

from phaseplane import cli
from phaseplane.studies.regress import MODEL, reference_cases

REFERENCE = Path(__file__).parents[1] / "reference"


def regress(capsys, fmu, reference=REFERENCE, *extra):
    code = cli.main(["regress", "--fmu", str(fmu), "--reference", str(reference), *extra])
    return code, capsys.readouterr()


def perturbed(fmu_path, tmp_path, old, new):
    """A copy of the FMU whose bundled model source has ``old`` replaced by ``new``."""
    target = tmp_path / f"{MODEL}.fmu"
    with zipfile.ZipFile(fmu_path) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename.startswith("resources/steering_pendulum_") and info.filename.endswith("/parameters.py"):
                assert old in data
                data = data.replace(old, new)
            zout.writestr(info, data)
    return target


def test_the_committed_references_pass(capsys, fmu_path):
    code, out = regress(capsys, fmu_path)
    assert code == 0, out.out
    assert "19/19 signals pass" in out.out
    assert out.out.count(" pass\n") == 19


def _rows(out):
    """(case, signal) -> table line of regress's output."""
    return {tuple(line.split()[:2]): line for line in out.splitlines()[2:-1]}


def test_a_changed_model_fails_naming_case_and_signal(capsys, fmu_path, tmp_path):
    """Static friction 0.2 -> 0.21 N.m changes the forced variants 3 and 4 only.

    Variants 1 and 2 have no friction; the free decays and the M_ext pulses
    happen to stop where they did.
    """
    fmu = perturbed(fmu_path, tmp_path, b'_p("M_TS0", 0.2,', b'_p("M_TS0", 0.21,')
    code, out = regress(capsys, fmu)
    assert code == 1
    rows = _rows(out.out)
    failed = {key for key, line in rows.items() if "FAIL" in line}
    assert failed == {(case, signal) for case in ("variant3_forced", "variant4_forced")
                      for signal in ("alpha", "alpha_dot")}
    assert out.out.splitlines()[-1].endswith(
        "failed: variant3_forced:alpha, variant3_forced:alpha_dot, variant4_forced:alpha, variant4_forced:alpha_dot")


def test_a_small_change_inside_the_tube_fails_on_the_max_error(capsys, fmu_path, tmp_path):
    fmu = perturbed(fmu_path, tmp_path, b'_p("J", 0.5,', b'_p("J", 0.5000001,')
    code, out = regress(capsys, fmu)
    assert code == 1
    assert _rows(out.out)["variant1_free", "alpha"].endswith(" 0/2001  FAIL")


def test_a_large_change_leaves_the_tube(capsys, fmu_path, tmp_path):
    """k 100 -> 150 N.m/rad: the forced amplitude falls by a third, far outside fmpy's tube."""
    fmu = perturbed(fmu_path, tmp_path, b'_p("k", 100.0,', b'_p("k", 150.0,')
    code, out = regress(capsys, fmu)
    assert code == 1
    outside = int(_rows(out.out)["variant1_forced", "alpha"].split()[3].split("/")[0])
    assert outside > 100


def test_regenerating_an_unchanged_model_changes_no_byte(capsys, fmu_path, tmp_path):
    assert cli.main(["regress", "--regenerate", "--fmu", str(fmu_path), "--reference", str(tmp_path)]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*reference_cases(), "README.md"])
    for case in reference_cases():
        # Written with the digits the tolerance needs: the CSVs too are identical.
        names = [p.name for p in (REFERENCE / case).iterdir()]
        _, mismatch, errors = filecmp.cmpfiles(REFERENCE / case, tmp_path / case, names, shallow=False)
        assert not mismatch and not errors, (case, mismatch, errors)
    assert regress(capsys, fmu_path, tmp_path)[0] == 0


@pytest.mark.parametrize("args, message", [
    (["--reference", "no/such/dir"], "reference directory not found"),
    (["--reference", "."], "no reference case"),
    (["--reference", str(REFERENCE), "--max-error", "0"], "max_error = 0.0 is not allowed"),
    (["--reference", str(REFERENCE), "--fmu", "no/such.fmu"], "FMU not found"),
])
def test_bad_arguments_exit_2_with_one_line(capsys, fmu_path, args, message):
    code = cli.main(["regress", "--fmu", str(fmu_path), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1


def test_a_malformed_case_exits_2(capsys, fmu_path, tmp_path):
    case = tmp_path / "broken"
    case.mkdir()
    (case / f"{MODEL}_ref.csv").write_text('"time","alpha"\n0.0,0.0\n0.01,0.0\n')
    (case / f"{MODEL}_ref.opt").write_text("StartTime, 0.0\nStopTime, soon\n")
    code, out = regress(capsys, fmu_path, tmp_path)
    assert code == 2
    assert "StopTime, soon" in out.err


def _reference_copy(tmp_path):
    copy = tmp_path / "reference"
    shutil.copytree(REFERENCE, copy)
    return copy


def _edit_rows(path, keep):
    """Rewrite the CSV at ``path`` with its data rows ``keep(rows)``; return the times kept."""
    header, *rows = path.read_text().splitlines(keepends=True)
    rows = keep(rows)
    path.write_text(header + "".join(rows))
    return [float(row.split(",")[0]) for row in rows]


def test_a_reference_cut_to_a_twentieth_of_its_rows_fails_naming_the_case(capsys, fmu_path, tmp_path):
    reference = _reference_copy(tmp_path)
    times = _edit_rows(reference / "variant1_free" / f"{MODEL}_ref.csv", lambda rows: rows[:len(rows) // 20])
    code, out = regress(capsys, fmu_path, reference)
    assert code == 1
    rows = _rows(out.out)
    assert {key for key, line in rows.items() if "FAIL" in line} == {("variant1_free", "time")}
    missing = round((20.0 - times[-1]) / 0.01)  # the .opt: StopTime 20 s, StepSize 10 ms
    assert (f"ends at t = {times[-1]:g} s, not at StopTime = 20 s: it covers {times[-1]:g} s of the experiment's "
            f"20 s ({missing} samples missing after it)") in rows["variant1_free", "time"]


def test_a_gap_in_a_reference_or_a_cut_input_fails(capsys, fmu_path, tmp_path):
    reference = _reference_copy(tmp_path)
    times = _edit_rows(reference / "variant2_free" / f"{MODEL}_ref.csv", lambda rows: rows[:500] + rows[650:])
    inputs = _edit_rows(reference / "variant4_M_ext" / f"{MODEL}_in.csv", lambda rows: rows[:1000])
    code, out = regress(capsys, fmu_path, reference)
    assert code == 1
    rows = _rows(out.out)
    assert {key for key, line in rows.items() if "FAIL" in line} == {("variant2_free", "time"),
                                                                     ("variant4_M_ext", "time")}
    assert f"1 gap ({times[499]:g}..{times[500]:g} s), 150 samples of 0.01 s missing" in rows["variant2_free", "time"]
    assert (f"{MODEL}_in.csv: ends at t = {inputs[-1]:g} s, not at the last step's start, StopTime - StepSize = "
            f"19.99 s") in rows["variant4_M_ext", "time"]


def test_a_reference_sampled_every_few_steps_covers_its_experiment(capsys, fmu_path, tmp_path):
    """Every 10th sample (0.1 s at StepSize 0.01 s) from 0 to 20 s: even, whole steps, complete."""
    reference = _reference_copy(tmp_path)
    _edit_rows(reference / "variant3_forced" / f"{MODEL}_ref.csv", lambda rows: rows[::10])
    code, out = regress(capsys, fmu_path, reference)
    assert code == 0, out.out
    assert _rows(out.out)["variant3_forced", "alpha"].split()[3] == "0/2001"
