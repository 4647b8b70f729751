"""The ``phaseplane`` subcommands ``paper``, ``run`` and ``analyze``.

Each ``_<command>(args)`` reads its arguments, calls the package's functions
and returns the exit code; :func:`phaseplane.cli.main` turns a ValueError,
OSError or FmuError into a one-line message and exit code 2, and so do these
commands' parsers for a malformed option.
"""

import json
import math
import sys
import time
from pathlib import Path

from . import add_fmu_option
from .. import _validate
from ..defaults import MAX_PERIOD, RUN_PERIODS, RUN_SHOWN_PERIODS, RUN_STEPS_PER_PERIOD
from ..errors import UsageError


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
    p.add_argument("--workers", type=int, default=2,
                   help="simulating processes (default 2; 0: all in this process)")
    add_fmu_option(p)
    _one_line_errors(p)
    p.set_defaults(func=_paper)


def _paper(args):
    from ..fmi.default_fmu import resolve_fmu
    from ..studies.paper import PaperConfig, run_paper

    if args.workers < 0:
        raise UsageError(f"--workers must be >= 0 (0: all in this process), got {args.workers}")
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
                                          "and write NAME.csv, NAME.json, NAME.png and NAME.svg into --out.")
    p.add_argument("assignments", nargs="*", metavar="NAME=VALUE", help="parameters, e.g. Luz=0 T_kin=0.1 np=5e-10")
    p.add_argument("--params", metavar="FILE.toml", help="parameters from a TOML file (command line wins)")
    p.add_argument("--free", action="store_true",
                   help="free vibration: M_w0 = 0 and, unless given, alpha_start = 0.05 rad")
    p.add_argument("--t-stop", type=float, help=f"stop time, s (default: {RUN_PERIODS} forcing periods when forced, "
                                                "the end of --m-ext-csv, else 10 s)")
    p.add_argument("--step", type=float, help="communication step = sample time, s (default: "
                                              f"T/{RUN_STEPS_PER_PERIOD}, a whole fraction of the forcing period T, "
                                              "when forced; else 1e-3)")
    p.add_argument("--m-ext-sine", nargs=2, type=float, metavar=("AMPLITUDE", "OMEGA"),
                   help="add M_ext = AMPLITUDE sin(OMEGA t) (N.m, rad/s) through the FMU input")
    p.add_argument("--m-ext-csv", metavar="FILE", help="add a measured moment M_ext(t) from a CSV file")
    p.add_argument("--m-ext-columns", nargs=2, default=("time", "M"), metavar=("TIME", "MOMENT"),
                   help="its time (s) and moment (N.m) columns (default: time M)")
    p.add_argument("--omega", type=float, help="forcing angular frequency for the analyses, rad/s (default: the "
                                               "generator's, the --m-ext-sine one if M_w0 = 0, else estimated from "
                                               "the input)")
    p.add_argument("--t-transient", type=float, help="start of the analysed steady part, s (default: found where "
                                                     "the stroboscopic map settles)")
    p.add_argument("--seed", type=int, default=0, help="seed of the measurement noise (default 0)")
    p.add_argument("--out", default=".", help="output directory (default: the current one)")
    p.add_argument("--name", default="run", help="file name stem, a plain name inside --out (default: run)")
    add_fmu_option(p)
    _one_line_errors(p)
    p.set_defaults(func=_run)


def _check_run(args):
    """The run's options, checked before anything runs (the grid is made of them), named as options."""
    for option in ("step", "t_stop", "omega"):
        if getattr(args, option) is not None:
            _validate.positive(getattr(args, option), f"--{option.replace('_', '-')}")
    if args.t_transient is not None:
        _validate.nonnegative(args.t_transient, "--t-transient")
    if Path(args.name).name != args.name or args.name in ("", ".", ".."):
        raise UsageError(f"--name must be a plain file name (its files go into --out), got {args.name!r}")


def _run(args):
    from ..fmi.default_fmu import resolve_fmu
    from ..noise import noise_sigma
    from ..parameters import load_toml, parse_assignments
    from ..plotting import phase_plane as plotting
    from ..records import write_record
    from ..simulation import add_measurement_noise, model_parameters, simulate

    _check_run(args)
    values = load_toml(args.params) if args.params else {}
    values.update(parse_assignments(args.assignments))
    parameters, M_const, noise = model_parameters(values, free=args.free)
    M_ext, m_ext_end = _external_moment(args, M_const)
    omega = None if args.free else _known_omega(args, parameters)
    t_stop, step = _run_grid(args, omega, m_ext_end)
    sigma = noise_sigma(noise, step)
    fmu = resolve_fmu(args.fmu)
    result = simulate(fmu, t_stop, step, M_ext, **parameters)
    record = {name: result[name] for name in result.dtype.names}
    measured = add_measurement_noise(record, sigma, args.seed) if sigma else record
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_record(out / f"{args.name}.csv", measured)
    entry = _run_readings(args, measured, parameters, omega, sigma)
    fig = _run_figure(args, parameters, M_const, entry, measured, record if sigma else None, (t_stop, step, sigma))
    inputs = {"M_ext": M_const, "m_ext_sine": dict(zip(("amplitude", "omega"), args.m_ext_sine or ())) or None,
              "m_ext_csv": ({"file": args.m_ext_csv, "columns": list(args.m_ext_columns)} if args.m_ext_csv
                            else None)}
    run = {"t_stop": t_stop, "step": step, "free": args.free, "noise": noise, "noise_sigma": sigma,
           "seed": args.seed, "fmu": str(fmu)}
    (out / f"{args.name}.json").write_text(json.dumps({"parameters": parameters, "inputs": inputs, "run": run,
                                                       **entry}, indent=1) + "\n")
    plotting.save(fig, out / args.name)
    print(f"phaseplane run: wrote {args.name}.csv, .json, .png, .svg in {out}", file=sys.stderr)
    return 0


def _run_grid(args, omega, m_ext_end):
    """(stop time, step), s: the options', else whole steps of whole forcing periods, else the measured moment's
    end or 10 s at 1 ms."""
    period = None if omega is None else 2.0 * math.pi / omega
    step = args.step or (1e-3 if period is None else period / RUN_STEPS_PER_PERIOD)
    t_stop = args.t_stop or m_ext_end or (10.0 if period is None else step * round(RUN_PERIODS * period / step))
    if m_ext_end is not None and t_stop > m_ext_end:
        raise UsageError(f"--t-stop {t_stop:g} s is past the end of {args.m_ext_csv} ({m_ext_end:g} s)")
    if args.t_transient is not None and args.t_transient >= t_stop:
        raise UsageError(f"--t-transient {args.t_transient:g} s is not before the stop time {t_stop:g} s")
    return t_stop, step


def _run_readings(args, measured, parameters, omega, sigma):
    """The forced readings of the run when it is forced and they can be read, else its free-motion readings."""
    from ..analysis.experiment import forced_readings, free_readings

    if not args.free and (omega is not None or args.m_ext_csv):
        try:
            return forced_readings(measured, parameters, omega, args.t_transient, sigma)
        except ValueError as e:
            if omega is not None:
                raise
            print(f"phaseplane run: {e}; reporting the free-motion readings only", file=sys.stderr)
    return free_readings(measured, parameters)


def _run_figure(args, parameters, M_const, entry, measured, exact, grid):
    """The run's figure: the free-motion one, or the forced one over the last RUN_SHOWN_PERIODS periods
    (``exact``: the record before its noise, or None); prints the readings' warnings."""
    from ..plotting import phase_plane as plotting

    t_stop, step, sigma = grid
    label = f"{args.name}: {' '.join(args.assignments) or 'Table 1'}"
    title = _run_title(args, parameters, M_const)
    if "readings" not in entry:
        return plotting.free_figure([plotting.free_row(label, measured, entry, parameters)], title,
                                    _footer(parameters, sigma, step))
    used = entry["readings"]
    T = 2.0 * math.pi / used["omega"]
    window = (max(0.0, t_stop - RUN_SHOWN_PERIODS * T), t_stop)
    row = plotting.forced_row(label, measured, entry, parameters, window, exact)
    for warning in used["warnings"]:
        print(f"phaseplane run: warning: {warning}", file=sys.stderr)
    return plotting.forced_figure([row], title, _footer(parameters, sigma, step) +
                                  f"\nTime history and Lissajous figure: the last {RUN_SHOWN_PERIODS} forcing "
                                  f"periods (T = {T:.4g} s); map and readings after t = {used['t_transient']:.4g} s.")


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


def _known_omega(args, parameters):
    """Forcing frequency known before the run, rad/s: --omega, the generator's, the sine's; else None."""
    if args.omega is not None:
        return args.omega
    if parameters["M_w0"] != 0.0 and parameters["omega"] > 0.0:
        return parameters["omega"]
    if args.m_ext_sine and args.m_ext_sine[1] > 0.0:
        return args.m_ext_sine[1]
    return None


def _run_title(args, parameters, constant):
    """What was run, e.g. "run: M_w = 1 sin(1 t) N.m" or "run: free vibration from alpha = 0.05 rad"."""
    if args.free:
        parts = [f"free vibration from alpha = {parameters['alpha_start']:g} rad"]
    else:
        parts = []
        if parameters["M_w0"] != 0.0:
            gap = f", generator freeplay {parameters['luz_gen']:g} N.m" if parameters["luz_gen"] else ""
            phase = f" + {parameters['phi']:g}" if parameters["phi"] else ""
            parts.append(f"M_w = {parameters['M_w0']:g} sin({parameters['omega']:g} t{phase}) N.m{gap}")
        if args.m_ext_sine:
            parts.append(f"M_ext = {args.m_ext_sine[0]:g} sin({args.m_ext_sine[1]:g} t) N.m")
        if args.m_ext_csv:
            parts.append(f"M_ext measured, from {Path(args.m_ext_csv).name}")
        if constant:
            parts.append(f"M_ext = {constant:g} N.m")
        parts = parts or ["no input, from the start state"]
    return f"{args.name}: " + " + ".join(parts)


def _footer(parameters, sigma, step):
    stated = ", ".join(f"{name}={value:g}" for name, value in parameters.items())
    noise = f"; noise sigma={sigma:.3g} rad" if sigma else ""
    return f"Parameters: {stated}; step {step:.4g} s{noise}"


def _register_analyze(subparsers):
    p = subparsers.add_parser("analyze", help="the phase-plane readings of any forced record CSV",
                              description="Loop area, harmonics, THD, Poincaré-map reading (period-N, "
                                          "quasi-periodic, chaotic or undetermined, and why) and 0-1 test of a "
                                          "periodically forced record, simulated or measured. What is not given "
                                          "is found in the record and reported: the forcing frequency (from the "
                                          "input column), the end of the transient, the noise level.")
    p.add_argument("record", metavar="RECORD.csv")
    p.add_argument("--time-column", default="time", help="time column, s (default time)")
    p.add_argument("--input-column", default="M_w", help="input moment column, N.m (default M_w)")
    p.add_argument("--output-column", default="alpha", help="response angle column, rad (default alpha)")
    p.add_argument("--velocity-column", help="angular velocity column, rad/s, for the map's points (default: "
                                             "alpha_dot if the record has it, else estimated from the angle)")
    p.add_argument("--omega", type=float, help="forcing angular frequency, rad/s (default: estimated from the "
                                               "input column)")
    p.add_argument("--t-transient", type=float, help="samples before this time are left out, s (default: found "
                                                     "where the stroboscopic map settles)")
    p.add_argument("--noise-sigma", type=float, help="standard deviation of the noise on the response, rad "
                                                     "(default: estimated from the record; 0: exact)")
    p.add_argument("--max-period", type=int, default=MAX_PERIOD,
                   help=f"largest period the map reading reports (default {MAX_PERIOD})")
    p.add_argument("--json", action="store_true", help="print all readings as JSON")
    _one_line_errors(p)
    p.set_defaults(func=_analyze)


def _analyze(args):
    from ..analysis.readings import analyze
    from ..records import read_record

    columns = [args.time_column, args.input_column, args.output_column]
    record = read_record(args.record, columns)
    velocity = args.velocity_column
    if velocity is None and "alpha_dot" not in columns:
        with open(args.record) as f:
            velocity = "alpha_dot" if "alpha_dot" in (name.strip().strip('"') for name in f.readline().split(",")) \
                else None
    alpha_dot = read_record(args.record, [args.time_column, velocity])[velocity] if velocity else None
    t, M_w, alpha = (record[name] for name in columns)
    readings = analyze(t, M_w, alpha, args.omega, t_transient=args.t_transient, noise_sigma=args.noise_sigma,
                       max_period=args.max_period, alpha_dot=alpha_dot)
    for warning in readings["warnings"]:
        print(f"phaseplane analyze: warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(readings, indent=1))
        return 0
    print(_analyze_text(readings, args))
    return 0


def _analyze_text(readings, args):
    """The readings as the text of ``phaseplane analyze``, saying which were given and which found."""
    from ..analysis.readings import map_summary

    first, strobe = readings["first_harmonic"], readings["poincare"]
    found = {"omega": "given" if args.omega is not None else f"+- {readings['omega_stderr']:.2g}, from the input",
             "t_transient": "given" if args.t_transient is not None else "found where the map settles",
             "noise": "given" if args.noise_sigma is not None else "estimated from the record"}
    chaos = "n/a (not run: the map is periodic, too short or still)" if readings["chaos_01"] is None \
        else f"{readings['chaos_01']:.3f}"
    lag = "n/a (no motion)" if first["phase"] is None else f"{first['phase']:.6g} rad"
    thd = "n/a (no motion)" if readings["thd"] is None else f"{readings['thd']:.4g}"
    gaps = "".join(f"\ngap               {gap['length']:.4g} s after t = {gap['start']:.6g} s" for gap in readings["gaps"])
    return (f"omega             {readings['omega']:.9g} rad/s ({found['omega']})\n"
            f"transient until   t = {readings['t_transient']:.6g} s ({found['t_transient']})\n"
            f"noise             {_noise_text(readings['noise'])} ({found['noise']}){gaps}\n"
            f"first harmonic    B1 = {first['amplitude']:.6g} rad, lag psi1 = {lag}\n"
            f"THD               {thd}\n"
            f"loop area         {readings['loop_area']:.6g} J/cycle "
            f"(pi M1 B1 sin psi1 = {readings['loop_area_first_harmonic']:.6g})\n"
            f"Poincaré map      {map_summary(readings)}; {strobe['distinct']} distinct of "
            f"{len(strobe['points'])} points" + (f"\n                  {strobe['reason']}" if strobe["reason"] else "")
            + f"\n0-1 test K        {chaos}")


def _noise_text(noise):
    """The noise model in words: "white, sigma 5e-04 rad", "AR(1), sigma ..., correlation time 20 ms", ..."""
    if noise["kind"] == "ar1":
        return f"AR(1), sigma {noise['sigma']:.3g} rad, correlation time {1e3 * noise['correlation_time']:.3g} ms"
    if noise["kind"] == "quantised":
        return f"quantised, step {noise['quantum']:.3g} rad, sigma {noise['sigma']:.3g} rad"
    if noise["kind"] == "none":
        return "none (an exact record)" if noise["sigma"] == 0 else \
            f"none shows (an exact record; sigma at most {noise['sigma']:.3g} rad)"
    return f"white, sigma {noise['sigma']:.3g} rad"


def _one_line_errors(parser):
    """argparse's own errors (a bad option or number, an unknown argument) in one line with exit code 2.

    An unknown argument would otherwise reach the top-level parser, which
    prints its usage first: the subcommand's parser refuses it itself.
    """
    def error(message):
        parser.exit(2, f"phaseplane: error: {parser.prog.split()[-1]}: {message} (see {parser.prog} --help)\n")

    parse_known_args = parser.parse_known_args

    def parse_all(args=None, namespace=None):
        namespace, extras = parse_known_args(args, namespace)
        if extras:
            error(f"unrecognized arguments: {' '.join(extras)}")
        return namespace, extras

    parser.error = error
    parser.parse_known_args = parse_all
