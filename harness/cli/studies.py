"""The ``phaseplane`` subcommands ``sweep``, ``freqresp`` and ``orbit``: studies of many runs on Dask."""

import argparse
import json
import math
from pathlib import Path

from . import add_dask_options, add_fmu_option, add_model_options, model_values
from .. import defaults
from ..errors import UsageError
from ..studies.settings import MAX_RUNS, RunSettings


def register(subparsers):
    """Add ``sweep``, ``freqresp`` and ``orbit``."""
    _register_sweep(subparsers)
    _register_freqresp(subparsers)
    _register_orbit(subparsers)


def float_list(text):
    """argparse type: ``"1,2.5,4"`` -> [1.0, 2.5, 4.0]."""
    try:
        values = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(map(math.isfinite, values)):
        raise argparse.ArgumentTypeError(f"expected finite comma-separated numbers, got {text!r}")
    return values


def _add_study_options(parser, periods_help):
    """The options every study command shares: model values, run settings, FMU and Dask."""
    add_model_options(parser)
    default = RunSettings()
    parser.add_argument("--t-transient", type=float, default=default.t_transient, metavar="S",
                        help=f"transient left out, s, rounded up to whole forcing periods "
                             f"(default {default.t_transient:g})")
    parser.add_argument("--periods", type=int, default=default.periods, metavar="N",
                        help=f"{periods_help} (default {default.periods})")
    parser.add_argument("--steps-per-period", type=int, default=default.steps_per_period, metavar="N",
                        help=f"communication steps per forcing period (default {default.steps_per_period})")
    add_fmu_option(parser)
    add_dask_options(parser)


def _run_settings(args):
    return RunSettings(t_transient=args.t_transient, periods=args.periods, steps_per_period=args.steps_per_period)


def _out_dir(args):
    """``--out``, created if missing."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _where(args):
    """Keyword arguments fmu, workers, scheduler, progress of the study functions."""
    return {"fmu": args.fmu, "workers": args.workers, "scheduler": args.scheduler, "progress": not args.no_progress}


# --- sweep ----------------------------------------------------------------------

def _register_sweep(subparsers):
    parser = subparsers.add_parser(
        "sweep", help="run a grid or random sample of simulations on Dask and tabulate their readings",
        description="Run the sweep of SPEC.toml (a [grid] or [random] sample over FMU / Table 1 parameters "
                    "and the excitation, [fixed] values, [run] settings, [[heatmap]] plots) on Dask; append "
                    "the readings to DIR/parts/*.parquet and DIR/results.csv; started again on the same DIR "
                    "it runs only what is missing. A run the FMU refuses is recorded with its message in the "
                    "error column; one sweep at a time writes to a DIR.")
    parser.add_argument("spec", metavar="SPEC.toml", help="the sweep specification")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory of results and plots")
    parser.add_argument("--retry-failed", action="store_true",
                        help="run again the runs that failed before in DIR (by default they count as done)")
    parser.add_argument("--force", action="store_true",
                        help=f"run a sweep of more than {MAX_RUNS} runs")
    add_fmu_option(parser)
    add_dask_options(parser)
    parser.set_defaults(func=_sweep)


def _sweep(args):
    from ..fmi.default_fmu import resolve_fmu
    from ..plotting.studies import sweep_heatmap
    from ..studies.runners import fmu_guid
    from ..studies.runs import study_client
    from ..studies.sweep import ResultStore, load_spec, run_sweep

    path = resolve_fmu(args.fmu)
    plan = load_spec(args.spec, fmu_guid(path), args.force)
    out = Path(args.out)
    store = ResultStore(out, plan.varied)
    # The store first: a second sweep on the same DIR is refused before a cluster starts.
    with store.writing(), study_client(args.workers, args.scheduler) as client:
        summary = run_sweep(plan, path, store, client, progress=not args.no_progress,
                            retry_failed=args.retry_failed)
    table = store.read()
    for plot in plan.heatmaps:
        sweep_heatmap(table, plot["reading"], plot["x"], plot["y"], plan.varied,
                      out / f"heatmap_{plot['reading']}_{plot['x']}_{plot['y']}.png")
    print(f"{summary['executed']} runs done, {summary['skipped']} already in {out}, {summary['failed']} failed; "
          f"{table.num_rows} results in {out / 'results.csv'}")
    n_failed = sum(1 for error in table.column("error").to_pylist() if error)
    if n_failed:
        print(f"{n_failed} runs in {out} failed: the error column of results.csv says why; --retry-failed "
              "runs them again")
    return 0


# --- freqresp -------------------------------------------------------------------

def _register_freqresp(subparsers):
    parser = subparsers.add_parser(
        "freqresp", help="first-harmonic amplitude and phase against forcing frequency, with eq. (17)",
        description="Amplitude and phase lag of the first harmonic of alpha against the forcing frequency, "
                    "for several amplitudes M_w0 (the describing-function view), with the linear transfer "
                    "function G(jω) of eq. (17) overlaid; writes freqresp.csv, .json and .png to DIR.")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory of the results")
    parser.add_argument("--omega", type=float_list, metavar="W1,W2,...",
                        help="forcing angular frequencies, rad/s (instead of the range options)")
    parser.add_argument("--omega-min", type=float, default=defaults.OMEGA_MIN,
                        help=f"lowest frequency, rad/s (default {defaults.OMEGA_MIN:g})")
    parser.add_argument("--omega-max", type=float, default=defaults.OMEGA_MAX,
                        help=f"highest frequency, rad/s (default {defaults.OMEGA_MAX:g})")
    parser.add_argument("--n-omega", type=int, default=defaults.N_OMEGA,
                        help=f"frequencies, log-spaced (default {defaults.N_OMEGA})")
    parser.add_argument("--amplitudes", type=float_list, default=list(defaults.AMPLITUDES), metavar="A1,A2,...",
                        help="forcing amplitudes M_w0, N.m (default "
                             f"{','.join(f'{a:g}' for a in defaults.AMPLITUDES)})")
    _add_study_options(parser, "steady forcing periods analysed per run")
    parser.set_defaults(func=_freqresp)


def _freqresp(args):
    import pyarrow.csv as pacsv

    from ..analysis.linear_model import damping_ratio, natural_frequency
    from ..plotting.studies import frequency_response_plot
    from ..simulation import model_parameters
    from ..studies.freqresp import frequencies, frequency_response

    omegas = args.omega or frequencies(args.omega_min, args.omega_max, args.n_omega)
    values = model_values(args)
    table = frequency_response(omegas, args.amplitudes, settings=_run_settings(args), **_where(args), **values)
    parameters = {name: value for name, value in model_parameters(values)[0].items() if name not in ("M_w0", "omega")}
    paths = [_out_dir(args) / f"freqresp.{ext}" for ext in ("csv", "json", "png")]
    pacsv.write_csv(table, paths[0])
    J, mu, k = parameters["J"], parameters["mu"], parameters["k"]
    linear = {"G0": 1.0 / k, "omega_0": natural_frequency(J, k), "xi": damping_ratio(J, mu, k)}
    paths[1].write_text(json.dumps({"parameters": parameters, "linear": linear, "rows": table.to_pylist()},
                                   indent=1))
    frequency_response_plot(table, parameters, paths[2])
    print(f"{table.num_rows} runs; wrote {', '.join(map(str, paths))}")
    return 0


# --- orbit ----------------------------------------------------------------------

def _register_orbit(subparsers):
    parser = subparsers.add_parser(
        "orbit", help="orbit (bifurcation) diagram: Poincaré-map alpha against a tunable excitation parameter",
        description="Step a tunable excitation parameter (omega, M_w0, phi, luz_gen or their Table 1 names "
                    "Omega, Ampl, Luz_gen) through its values in one continuing simulation (each value starts "
                    "from the previous end state), record the stroboscopic map after each transient; writes "
                    "orbit.csv and orbit.png to DIR.")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory of the results")
    parser.add_argument("--parameter", default=defaults.ORBIT_PARAMETER,
                        help="the tunable parameter stepped (omega, M_w0, phi, luz_gen or Table 1 names "
                             f"Omega, Ampl, Luz_gen; default {defaults.ORBIT_PARAMETER})")
    parser.add_argument("--values", type=float_list, metavar="V1,V2,...", help="its values (instead of the range)")
    parser.add_argument("--start", type=float, help="first value of a range")
    parser.add_argument("--stop", type=float, help="last value of a range")
    parser.add_argument("--num", type=int, default=defaults.ORBIT_NUM,
                        help=f"values in the range (default {defaults.ORBIT_NUM})")
    parser.add_argument("--direction", choices=("up", "down", "both"), default=defaults.DIRECTION,
                        help=f"step the values up, down or both (two branches; default {defaults.DIRECTION})")
    parser.add_argument("--strobe-phase", type=float, default=defaults.STROBE_PHASE, metavar="RAD",
                        help="forcing phase omega*t + phi of the map instants, rad (default "
                             f"{defaults.STROBE_PHASE:g})")
    _add_study_options(parser, "map points (forcing periods) recorded per value")
    parser.set_defaults(func=_orbit)


def _orbit(args):
    import numpy as np
    import pyarrow.csv as pacsv

    from ..model.parameters import PARAMETERS
    from ..plotting.studies import orbit_plot
    from ..studies.orbit import orbit_diagram, tunable_name

    values = args.values
    if values is None:
        if args.start is None or args.stop is None or args.num < 1:
            raise UsageError("give --values, or --start and --stop (and --num >= 1)")
        values = np.linspace(args.start, args.stop, args.num).tolist()
    table = orbit_diagram(args.parameter, values, settings=_run_settings(args), direction=args.direction,
                          strobe_phase=args.strobe_phase, **_where(args), **model_values(args))
    csv_path, png_path = _out_dir(args) / "orbit.csv", _out_dir(args) / "orbit.png"
    pacsv.write_csv(table.rename_columns(["branch", args.parameter, "index", "alpha", "alpha_dot",
                                          "classification"]), csv_path)
    orbit_plot(table, args.parameter, PARAMETERS[tunable_name(args.parameter)].unit, png_path)
    print(f"{table.num_rows} map points; wrote {csv_path}, {png_path}")
    return 0
