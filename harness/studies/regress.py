"""Reference results in the FMI cross-check layout, and the regression check against them.

A reference directory holds one folder per case, laid out as in the FMI
cross-check repository (``<Model>_ref.csv``, ``<Model>_in.csv`` where the case
has an input, ``<Model>_ref.opt``, ``ReadMe.md``), plus ``parameters.toml``:
the start values that differ from the FMU's defaults (Table 1). The cases
are the four variants of the paper x free/forced and one driven by the input
``M_ext``; they are rewritten by::

    phaseplane regress --regenerate --reference tests/reference

``phaseplane regress --fmu FMU --reference DIR`` simulates every case of DIR
and compares each signal of ``_ref.csv`` with a tolerance tube
(``fmpy.util.validate_signal``: catches a changed shape) and a strict bound
on the largest absolute error (catches any change at all). A reference must
cover its experiment: samples from the ``.opt`` StartTime to its StopTime,
evenly spaced at a whole number of StepSizes, none missing, all finite (and
an input table from the start to the last step); a case whose reference is
cut, gapped or coarser than its StepSize allows fails without being run,
naming what is missing. Exit code 0 when every case passes, 1 when any
fails, 2 on bad arguments. The FMU runs in a
fresh process (:mod:`phaseplane.fmi.fresh_process`), so that what is tested
and written is the FMU's own behaviour, apart from whatever this process has
imported, and a crash of the FMU is reported, not suffered.

The references are written with the digits the comparison needs and no more
(:data:`DECIMALS`): regenerating them on an unchanged model changes no byte,
on this machine or another whose last bits differ, and a real change of the
model shows as a readable diff.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy.util import validate_signal

from .. import _validate
from ..defaults import MAX_ERROR
from ..fmi.default_fmu import resolve_fmu
from ..fmi.fresh_process import run_isolated
from ..parameters import load_toml
from ..records import read_record, write_record
from ..simulation import FREE_ALPHA_START
from .variants import VARIANTS

MODEL = "SteeringPendulum"
T_STOP, STEP = 20.0, 0.01
OUTPUTS = ("alpha", "alpha_dot")
# Decimals of the reference values (rad, rad/s, N.m, s): rounding to 1e-10
# costs at most 5e-11 of the 1e-9 tolerance, and a difference in the last
# bits of a result (~1e-17) moves a rounded value with odds of ~1e-7.
DECIMALS = 10
FREE = {"M_w0": 0.0, "alpha_start": FREE_ALPHA_START}


def _m_ext_pulses(t):
    """Two pulses of external moment (N.m): break away, stick, break away the other way."""
    return 0.5 if 1.0 <= t < 6.0 else -0.8 if 10.0 <= t < 12.5 else 0.0


@dataclass(frozen=True)
class Case:
    """One reference case: start values (beyond the defaults) and an optional input ``M_ext(t)``."""

    description: str
    parameters: dict
    M_ext: object = None
    outputs: tuple = OUTPUTS


def reference_cases():
    """The committed cases by folder name: variants 1-4 x free/forced, and an ``M_ext``-driven one."""
    cases = {}
    for number, (name, parameters) in VARIANTS.items():
        cases[f"variant{number}_free"] = Case(
            f"variant {number} ({name}), free vibration from alpha = {FREE_ALPHA_START} rad",
            {**parameters, **FREE})
        cases[f"variant{number}_forced"] = Case(
            f"variant {number} ({name}), forced by M_w0*sin(omega*t) from rest", dict(parameters))
    cases["variant4_M_ext"] = Case(
        "variant 4, generator off, driven by two pulses of the input M_ext (0.5 N.m on [1, 6) s, "
        "-0.8 N.m on [10, 12.5) s), held over each communication step",
        {"M_w0": 0.0}, M_ext=_m_ext_pulses, outputs=(*OUTPUTS, "M_w"))
    return cases


# --- writing -----------------------------------------------------------------

def regenerate(directory, fmu=None):
    """Simulate :func:`reference_cases` on ``fmu`` (default: the package's own) and write them under ``directory``.

    Returns
    -------
    list of pathlib.Path
        The case folders written.
    """
    directory = Path(directory)
    cases = reference_cases()
    times = STEP * np.arange(round(T_STOP / STEP) + 1)
    inputs = {name: None if case.M_ext is None else (times, [case.M_ext(t) for t in times.tolist()])
              for name, case in cases.items()}
    runs = [_run(case.parameters, inputs[name], case.outputs, 0.0, T_STOP, STEP) for name, case in cases.items()]
    written = []
    for (name, case), record in zip(cases.items(), run_isolated(resolve_fmu(fmu), runs)):
        if isinstance(record, str):
            raise ValueError(f"reference case {name} failed: {record}")
        folder = directory / name
        folder.mkdir(parents=True, exist_ok=True)
        _write_case(folder, name, case, record, inputs[name])
        written.append(folder)
    (directory / "README.md").write_text(_directory_readme(written))
    return written


def _run(parameters, M_ext, outputs, t_start, t_stop, step):
    """Keyword arguments of one run of :func:`phaseplane.fmi.fresh_process.run_isolated`."""
    return {"parameters": parameters, "M_ext": M_ext, "outputs": tuple(outputs), "start_time": t_start,
            "t_stop": t_stop, "step_size": step}


def _write_case(folder, name, case, record, inputs):
    write_record(folder / f"{MODEL}_ref.csv", record, DECIMALS)
    if inputs is not None:
        write_record(folder / f"{MODEL}_in.csv", {"time": inputs[0], "M_ext": inputs[1]}, DECIMALS)
    (folder / f"{MODEL}_ref.opt").write_text(
        f"StartTime,    0.0\nStopTime,     {T_STOP!r}\nStepSize,     {STEP!r}\nRelTolerance, 1e-6\n")
    (folder / "parameters.toml").write_text(
        "[parameters]\n" + "".join(f"{key} = {value!r}\n" for key, value in case.parameters.items()))
    (folder / "ReadMe.md").write_text(_case_readme(name, case))


def _case_readme(name, case):
    inputs = f"- `{MODEL}_in.csv`: the input M_ext, held from each row's time to the next.\n" if case.M_ext else ""
    return f"""# {name}

{case.description[0].upper() + case.description[1:]}.

- `{MODEL}_ref.csv`: time and {", ".join(case.outputs)}, from the exact solver (solver 0).
{inputs}- `{MODEL}_ref.opt`: start, stop, communication step (s).
- `parameters.toml`: start values that differ from the FMU's defaults (Table 1).

Regenerate with `phaseplane regress --regenerate --reference tests/reference`.
"""


def _directory_readme(folders):
    listing = "".join(f"- `{folder.name}`\n" for folder in folders)
    return f"""# Reference results of {MODEL}.fmu

One folder per case in the FMI cross-check layout (`{MODEL}_ref.csv`, `{MODEL}_in.csv` where the case
has an input, `{MODEL}_ref.opt`, `ReadMe.md`) plus `parameters.toml`, the start values that differ from
the FMU's defaults. Check a build against them with

    phaseplane regress --fmu dist/{MODEL}.fmu --reference tests/reference

and, after an intended change of the model, rewrite them (then review the diff) with

    phaseplane regress --regenerate --reference tests/reference

{listing}"""


# --- comparing ---------------------------------------------------------------

@dataclass
class SignalResult:
    """The comparison of one signal of one case."""

    case: str
    signal: str
    max_error: float
    outside_tube: int
    samples: int
    passed: bool
    message: str = ""


def load_case(folder):
    """Options, start values, input table ``(times, M_ext)`` or None, and reference record of a case folder.

    Raises
    ------
    ValueError
        If a file is missing or malformed (the message names it).
    """
    options = _read_opt(folder / f"{MODEL}_ref.opt")
    parameters = load_toml(folder / "parameters.toml") if (folder / "parameters.toml").is_file() else {}
    reference = read_record(folder / f"{MODEL}_ref.csv")
    inputs = folder / f"{MODEL}_in.csv"
    table = read_record(inputs, ["time", "M_ext"]) if inputs.is_file() else None
    return options, parameters, None if table is None else (table["time"], table["M_ext"]), reference


def _read_opt(path):
    try:
        lines = path.read_text().splitlines()
    except OSError as e:
        raise ValueError(f"cannot read {path}: {e.strerror}") from None
    options = {}
    for line in filter(str.strip, lines):
        key, _, value = line.partition(",")
        try:
            options[key.strip()] = float(value)
        except ValueError:
            raise ValueError(f"{path}: expected KEY, NUMBER, got {line!r}") from None
    missing = {"StartTime", "StopTime", "StepSize"} - set(options)
    if missing:
        raise ValueError(f"{path}: missing {', '.join(sorted(missing))}")
    return options


def coverage_problems(options, reference, inputs):
    """What the reference record (and input table) of a case lack to cover its experiment.

    Parameters
    ----------
    options : dict
        The case's ``.opt`` values (StartTime, StopTime, StepSize, s).
    reference : dict of numpy.ndarray
        The reference record: ``time`` and the signals.
    inputs : tuple of numpy.ndarray or None
        The input table ``(times, values)``, held from each time to the next.

    Returns
    -------
    list of str
        One line per problem; empty when the reference covers the experiment.
    """
    start, stop, step = options["StartTime"], options["StopTime"], options["StepSize"]
    problems = _sampling_problems(f"{MODEL}_ref.csv", reference["time"], start, stop, step)
    problems += [f"{MODEL}_ref.csv: {name} has {np.count_nonzero(~np.isfinite(values))} samples that are not "
                 f"finite" for name, values in reference.items() if not np.all(np.isfinite(values))]
    if inputs is not None:
        problems += _sampling_problems(f"{MODEL}_in.csv", inputs[0], start, stop, step, held=True)
    return problems


def _sampling_problems(name, t, start, stop, step, held=False):
    """Why the times ``t`` are not an even sampling of [start, stop] at a whole number of steps.

    A ``held`` table (an input, held from each time to the next) needs its
    last sample at the last step's start, stop - step, and may reach beyond.
    """
    slack = 1e-6 * step
    if t.size < 2 or not (math.isfinite(step) and step > 0 and stop > start):
        return [f"{name}: {t.size} samples cannot cover t = {start!r}..{stop!r} s at StepSize {step!r} s"]
    spacing = float(np.median(np.diff(t)))
    problems = []
    if abs(spacing / step - round(spacing / step)) * step > slack or round(spacing / step) < 1:
        problems.append(f"{name}: sampled every {spacing:g} s, not at a whole number of StepSizes ({step:g} s)")
        spacing = step
    if t[0] > start + slack or (not held and t[0] < start - slack):
        problems.append(f"{name}: starts at t = {t[0]:g} s, not at StartTime = {start:g} s "
                        f"({max(round((t[0] - start) / spacing), 0)} samples missing before it)")
    end, what = (stop - step, "the last step's start, StopTime - StepSize") if held else (stop, "StopTime")
    if t[-1] < end - slack or (not held and t[-1] > end + slack):
        problems.append(f"{name}: ends at t = {t[-1]:g} s, not at {what} = {end:g} s: it covers "
                        f"{t[-1] - t[0]:g} s of the experiment's {stop - start:g} s "
                        f"({max(round((end - t[-1]) / spacing), 0)} samples missing after it)")
    gaps = np.flatnonzero(np.diff(t) > spacing + slack)
    if gaps.size:
        missing = int(np.sum(np.round(np.diff(t)[gaps] / spacing) - 1))
        shown = ", ".join(f"{t[i]:g}..{t[i + 1]:g} s" for i in gaps[:3]) + (", ..." if gaps.size > 3 else "")
        problems.append(f"{name}: {gaps.size} gap{'s' * (gaps.size > 1)} ({shown}), {missing} samples of "
                        f"{spacing:g} s missing")
    return problems


def _compare_case(case, reference, result, max_error):
    """SignalResults of one case: ``result`` is a run's record, or the message of its FmuError."""
    signals = [name for name in reference if name != "time"]
    if isinstance(result, str):
        return [SignalResult(case, name, math.nan, 0, 0, False, result.splitlines()[0]) for name in signals]
    return [_compare_signal(case, name, result["time"], result[name], reference["time"], reference[name],
                            max_error) for name in signals]


def _compare_signal(case, signal, t, y, t_ref, y_ref, max_error):
    _, _, _, outside = validate_signal(t, y.astype(float), t_ref.copy(), y_ref)
    error = float(np.max(np.abs(np.interp(t_ref, t, y) - y_ref)))
    passed = not outside.any() and error <= max_error
    return SignalResult(case, signal, error, int(outside.sum()), int(t.size), passed)


def regress(reference="tests/reference", fmu=None, max_error=MAX_ERROR) -> list:
    """Compare ``fmu`` (default: the package's own) with every case folder of ``reference``.

    Parameters
    ----------
    reference : str or path-like
        Directory of case folders, each with a ``SteeringPendulum_ref.csv``.
    fmu : str or path-like, optional
        The FMU under test.
    max_error : float
        Largest allowed absolute error per sample, in the signal's unit.

    Returns
    -------
    list of SignalResult
        One per case and signal; ``passed`` tells the verdict.

    Raises
    ------
    ValueError
        If ``reference`` is not a directory or holds no case, or a case
        folder is malformed.
    """
    max_error = _validate.positive(max_error, "max_error")
    if not Path(reference).is_dir():
        raise ValueError(f"reference directory not found: {reference}")
    folders = sorted(path.parent for path in Path(reference).glob(f"*/{MODEL}_ref.csv"))
    if not folders:
        raise ValueError(f"no reference case (*/{MODEL}_ref.csv) under {reference}")
    cases = {folder.name: load_case(folder) for folder in folders}
    problems = {name: coverage_problems(options, reference, M_ext)
                for name, (options, _, M_ext, reference) in cases.items()}
    runnable = [name for name in cases if not problems[name]]
    runs = [_run(parameters, M_ext, [signal for signal in reference if signal != "time"], options["StartTime"],
                 options["StopTime"], options["StepSize"])
            for options, parameters, M_ext, reference in map(cases.get, runnable)]
    results = dict(zip(runnable, run_isolated(resolve_fmu(fmu), runs))) if runs else {}
    rows = []
    for name, (*_, reference) in cases.items():
        if problems[name]:
            rows.append(SignalResult(name, "time", math.nan, 0, reference["time"].size, False,
                                     "reference does not cover the experiment: " + "; ".join(problems[name])))
        else:
            rows += _compare_case(name, reference, results[name], max_error)
    return rows
