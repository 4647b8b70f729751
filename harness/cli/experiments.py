"""The ``phaseplane`` subcommands ``paper``, ``run`` and ``analyze``.

Each ``_<command>(args)`` reads its arguments, calls the package's functions
and returns the exit code; :func:`phaseplane.cli.main` turns a ValueError,
OSError or FmuError into a one-line message and exit code 2.
"""

import json
import math
import sys
import time
from pathlib import Path

from . import UsageError, add_fmu_option


def register(subparsers):
    """Add the ``paper``, ``run`` and ``analyze`` subcommands."""
    _register_paper(subparsers)
    _register_run(subparsers)
    _register_analyze(subparsers)


def _register_paper(subparsers):
    p = subparsers.add_parser("paper", help="the paper's experiment set: figures 10-13, records, report",
                              description="Four variants x (free, forced, forced with noise) with Table 1 "
                                          "settings: CSV records, Figs. 10-13 (PNG, SVG), report.md, summary.json.")
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--workers", type=int, default=2, help="simulating processes (default 2)")
    add_fmu_option(p)
    p.set_defaults(func=_paper)


def _paper(args):
    from ..fmi.default_fmu import resolve_fmu
    from ..studies.paper import PaperConfig, run_paper

    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    fmu = resolve_fmu(args.fmu)
    started = time.perf_counter()
    run_paper(args.out, fmu, PaperConfig(), workers=args.workers)
    print(f"phaseplane paper: done in {time.perf_counter() - started:.1f} s; see {Path(args.out) / 'report.md'}",
          file=sys.stderr)
    return 0


def _register_run(subparsers):
    p = subparsers.add_parser("run", help="one experiment: record CSV, readings JSON, figure",
                              description="Simulate one experiment with any parameters (FMU or Table 1 names, "
                                          "NAME=VALUE or --params FILE.toml; np or sigma add measurement noise) "
                                          "and write NAME.csv, NAME.json, NAME.png and NAME.svg.")
    p.add_argument("assignments", nargs="*", metavar="NAME=VALUE", help="parameters, e.g. Luz=0 T_kin=0.1 np=5e-10")
    p.add_argument("--params", metavar="FILE.toml", help="parameters from a TOML file (command line wins)")
    p.add_argument("--free", action="store_true",
                   help="free vibration: M_w0 = 0 and, unless given, alpha_start = 0.05 rad")
    p.add_argument("--t-stop", type=float, help="stop time, s (default 10 s free, 10 forcing periods forced, "
                                                "or the end of --m-ext-csv)")
    p.add_argument("--step", type=float, default=1e-3, help="communication step = sample time, s (default 1e-3)")
    p.add_argument("--m-ext-sine", nargs=2, type=float, metavar=("AMPLITUDE", "OMEGA"),
                   help="add M_ext = AMPLITUDE sin(OMEGA t) (N.m, rad/s) through the FMU input")
    p.add_argument("--m-ext-csv", metavar="FILE", help="add a measured moment M_ext(t) from a CSV file")
    p.add_argument("--m-ext-columns", nargs=2, default=("time", "M"), metavar=("TIME", "MOMENT"),
                   help="its time (s) and moment (N.m) columns (default: time M)")
    p.add_argument("--omega", type=float, help="forcing angular frequency for the analyses, rad/s (default: "
                                               "the generator's, or the --m-ext-sine one if M_w0 = 0)")
    p.add_argument("--t-transient", type=float, help="start of the analysed steady part, s (default: half the run)")
    p.add_argument("--seed", type=int, default=0, help="seed of the measurement noise (default 0)")
    p.add_argument("--out", default=".", help="output directory (default: the current one)")
    p.add_argument("--name", default="run", help="file name stem (default: run)")
    add_fmu_option(p)
    p.set_defaults(func=_run)


def _run(args):
    from ..analysis.experiment import forced_readings, free_readings
    from ..fmi.default_fmu import resolve_fmu
    from ..fmi.driver import FmuRunner
    from ..noise import noise_sigma
    from ..parameters import load_toml, parse_assignments
    from ..plotting import phase_plane as plotting
    from ..records import write_record
    from ..simulation import add_measurement_noise, model_parameters, run_segments

    values = load_toml(args.params) if args.params else {}
    values.update(parse_assignments(args.assignments))
    parameters, M_const, noise = model_parameters(values, free=args.free)
    sigma = noise_sigma(noise, args.step)
    M_ext, m_ext_end = _external_moment(args, M_const)
    t_stop = args.t_stop or m_ext_end or _default_t_stop(args, parameters)
    if m_ext_end is not None and t_stop > m_ext_end:
        raise UsageError(f"--t-stop {t_stop:g} s is past the end of {args.m_ext_csv} ({m_ext_end:g} s)")
    fmu = resolve_fmu(args.fmu)
    with FmuRunner(fmu) as runner:
        record = run_segments(runner, parameters, [(t_stop, args.step)], M_ext)
    measured = add_measurement_noise(record, sigma, args.seed) if sigma else record
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_record(out / f"{args.name}.csv", measured)
    label = f"{args.name}: {' '.join(args.assignments) or 'Table 1'}" + (" (free)" if args.free else "")
    omega = None if args.free else _analysis_omega(args, parameters)
    if omega is None:
        entry = free_readings(measured, parameters)
        fig = plotting.free_figure([plotting.free_row(label, measured, entry, parameters)], "Free vibration",
                                   _footer(parameters))
    else:
        t_transient = t_stop / 2 if args.t_transient is None else args.t_transient
        entry = forced_readings(measured, parameters, omega, t_transient, sigma or None)
        row = plotting.forced_row(label, measured, entry, {**parameters, "omega": omega}, (0.0, t_stop),
                                  t_transient, record if sigma else None)
        fig = plotting.forced_figure([row], "Forced vibration", _footer(parameters, sigma))
    (out / f"{args.name}.json").write_text(json.dumps({"parameters": parameters, **entry}, indent=1) + "\n")
    plotting.save(fig, out / args.name)
    print(f"phaseplane run: wrote {args.name}.csv, .json, .png, .svg in {out}", file=sys.stderr)
    return 0


def _default_t_stop(args, parameters):
    """10 s free, else 10 forcing periods rounded to whole steps, s."""
    if args.free or not parameters["omega"] > 0:
        return 10.0
    return args.step * round(10 * 2.0 * math.pi / parameters["omega"] / args.step)


def _external_moment(args, constant):
    """M_ext(t) from the options (None if none), and the end time of a measured moment (or None)."""
    from ..records import read_record
    from ..simulation import measured_moment, sinusoid

    parts, end = [], None
    if args.m_ext_sine:
        parts.append(sinusoid(*args.m_ext_sine))
    if args.m_ext_csv:
        columns = read_record(args.m_ext_csv, list(args.m_ext_columns))
        t, M = (columns[name] for name in args.m_ext_columns)
        parts.append(measured_moment(t, M))
        end = float(t[-1])
    if constant:
        parts.append(lambda t: constant)
    if not parts:
        return None, end
    return (lambda t: sum(part(t) for part in parts)), end


def _analysis_omega(args, parameters):
    """Forcing frequency for the analyses, rad/s, or None when nothing is known to force periodically."""
    if args.omega is not None:
        if not args.omega > 0:
            raise UsageError(f"--omega must be > 0, got {args.omega}")
        return args.omega
    if parameters["M_w0"] != 0.0 and parameters["omega"] > 0.0:
        return parameters["omega"]
    if args.m_ext_sine and args.m_ext_sine[1] > 0.0:
        return args.m_ext_sine[1]
    if args.m_ext_csv:
        print("phaseplane run: no forcing frequency known for the measured moment (give --omega); "
              "reporting the free-motion readings only", file=sys.stderr)
    return None


def _footer(parameters, sigma=0.0):
    stated = ", ".join(f"{name}={value:g}" for name, value in parameters.items())
    return f"Parameters: {stated}" + (f"; noise sigma={sigma:.3g} rad" if sigma else "")


def _register_analyze(subparsers):
    p = subparsers.add_parser("analyze", help="the phase-plane readings of any forced record CSV",
                              description="Loop area, harmonics, THD, Poincaré-map reading and 0-1 test of a "
                                          "record forced at OMEGA (simulated or measured).")
    p.add_argument("record", metavar="RECORD.csv")
    p.add_argument("--time-column", default="time", help="time column, s (default time)")
    p.add_argument("--input-column", default="M_w", help="input moment column, N.m (default M_w)")
    p.add_argument("--output-column", default="alpha", help="response angle column, rad (default alpha)")
    p.add_argument("--omega", type=float, required=True, help="forcing angular frequency, rad/s")
    p.add_argument("--t-transient", type=float, default=0.0, help="samples before this time are left out, s")
    p.add_argument("--noise-sigma", type=float, help="standard deviation of the noise on the response, rad")
    p.add_argument("--json", action="store_true", help="print all readings as JSON")
    p.set_defaults(func=_analyze)


def _analyze(args):
    from ..analysis.readings import analyze
    from ..records import read_record

    if args.noise_sigma is not None and not args.noise_sigma >= 0:
        raise UsageError(f"--noise-sigma must be >= 0, got {args.noise_sigma}")
    columns = [args.time_column, args.input_column, args.output_column]
    record = read_record(args.record, columns)
    t, M_w, alpha = (record[name] for name in columns)
    readings = analyze(t, M_w, alpha, args.omega, t_transient=args.t_transient, noise_sigma=args.noise_sigma)
    if args.json:
        print(json.dumps(readings, indent=1))
        return 0
    first, strobe = readings["first_harmonic"], readings["poincare"]
    chaos = "n/a (too few map points)" if readings["chaos_01"] is None else f"{readings['chaos_01']:.3f}"
    print(f"first harmonic    B1 = {first['amplitude']:.6g}, lag psi1 = {first['phase']:.6g} rad\n"
          f"THD               {readings['thd']:.4g}\n"
          f"loop area         {readings['loop_area']:.6g} J/cycle "
          f"(pi M1 B1 sin psi1 = {readings['loop_area_first_harmonic']:.6g})\n"
          f"Poincaré map      {strobe['classification']}, {strobe['distinct']} distinct of "
          f"{len(strobe['points'])} points\n"
          f"0-1 test K        {chaos}")
    return 0
