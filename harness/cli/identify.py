"""The ``phaseplane identify`` subcommand: the model's parameters from a record of moment and angle."""

import json


def add_record_options(parser, workers_help):
    """The record file and its columns, --json, --plot, --seed, --workers, --no-progress and --held-input
    (identify, diagnose)."""
    parser.add_argument("record", help="CSV file with a header line of column names")
    parser.add_argument("--time-column", default="time", help="time column, s (default: time)")
    parser.add_argument("--input-column", default="M_w", help="moment column, N.m (default: M_w)")
    parser.add_argument("--output-column", default="alpha", help="angle column, rad (default: alpha)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--plot", metavar="FILE", help="PNG of the record against the fitted model(s)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the global stage (default 0)")
    parser.add_argument("--workers", type=int, default=1, help=workers_help)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (stderr)")
    parser.add_argument("--held-input", action="store_true",
                        help="the moment was held over each sample step (a record of an FMU run, the FMI rule); "
                             "default: samples of a continuous moment, modelled between them")


def read_columns(args):
    """(t, M, alpha) of the record the arguments name."""
    from ..records import read_record

    return read_record(args.record, [args.time_column, args.input_column, args.output_column]).values()


def register(subparsers):
    """Add ``phaseplane identify`` to the command's subparsers."""
    parser = subparsers.add_parser(
        "identify", help="estimate J, mu, k, alpha_0, M_TK0, M_TS0 from a record of moment and angle",
        description="Fit simulations of the model to the record's angle, the input the record's moment as "
                    "sampled from a continuous one (or held over each step, --held-input), the residuals "
                    "whitened by the angle's noise model: equation-error guess, differential evolution on the record's "
                    "beginning, least squares on the whole record, profile over M_TS0. Prints the estimates "
                    "with 95 % confidence intervals, the correlations and warnings where the record does not "
                    "determine a parameter.")
    add_record_options(parser, "processes for the simulations (default 1; more pay on long records only)")
    parser.add_argument("--fix", nargs="+", action="extend", default=[], metavar="NAME=VALUE",
                        help="known values, not estimated (FMU or Table 1 names, e.g. K=100 alpha_start=0)")
    parser.add_argument("--global-iterations", type=int, default=12,
                        help="differential-evolution generations, 0 for none (default 12)")
    parser.add_argument("--global-window", type=float, default=2.0,
                        help="seconds of the record's beginning the global stage fits (default 2)")
    parser.set_defaults(func=_identify)


def _identify(args):
    from ..identification.estimate import fitted_angle, identify
    from ..parameters import parse_assignments, resolve

    t, M, alpha = read_columns(args)
    fmu_values, noise = resolve(parse_assignments(args.fix))
    if noise:
        raise ValueError(f"--fix {', '.join(noise)}: noise is not a model parameter")
    report = identify(t, M, alpha, fixed=fmu_values, seed=args.seed, global_iterations=args.global_iterations,
                      global_window=args.global_window, workers=args.workers, progress=not args.no_progress,
                      held=args.held_input)
    if args.plot:
        from ..identification.estimate import prepare_fit_record
        from ..plotting.identify import identification_plot

        record = prepare_fit_record(t, M, alpha, held=args.held_input)
        identification_plot(args.plot, record.t, record.M, record.alpha, fitted_angle(report, record))
    print(json.dumps(report, indent=2) if args.json else _text(report))
    return 0


def _text(report):
    """The report as a short table and its warnings."""
    lines = [f"{'name':16s} {'estimate':>12s}   95 % interval"]
    estimates = {**report["estimates"], **report["initial_state"]["estimates"]}
    intervals = {**report["ci95"], **report["initial_state"]["ci95"]}
    for name, value in estimates.items():
        ci = intervals[name]
        note = "fixed" if name in report["fixed"] else "not identifiable" if ci is None else \
            f"[{ci[0]:.6g}, {ci[1]:.6g}]"
        lines.append(f"{name:16s} {value:12.6g}   {note}")
    chi2 = report["chi2"]
    per_sample = "" if chi2 is None else f", chi2/N {chi2 / report['residual']['samples']:.3f}"
    noise = report["record"]["noise"]
    lines.append(f"residual rms {report['residual_rms']:.4g} rad{per_sample} (noise {noise['kind']}, "
                 f"{noise['sigma']:.3g} rad), lag-1 autocorrelation {report['residual']['lag1_autocorrelation']:.3f}, "
                 f"input {report['record']['input']['kind']}, {report['wall_s']:.1f} s"
                 + ("" if report["converged"] else ", NOT CONVERGED"))
    lines += [f"warning: {w}" for w in report["warnings"]]
    return "\n".join(lines)
