"""The paper's experiment set: four variants x (free, forced, forced with noise).

:func:`run_paper` simulates the eight runs (free and forced per variant; the
noisy record is the forced one plus measurement noise, since noise does not
act on the model) on two processes with one FMU instance each, reads them
here meanwhile, draws the figures on two processes again, and writes to the
output directory:

- ``variant<N>_<experiment>.csv``: one record per run, fmpy's CSV format;
- ``fig10_noise``, ``fig11_free``, ``fig12_forced``, ``fig13_forced_noise``
  (``.png`` and ``.svg``): the paper's figures, one row per variant;
- ``summary.json``: per run the readings of :func:`phaseplane.analysis.readings.analyze`
  (forced) or the resting state (free), and the energy balance residual;
- ``report.md``: the same as tables.

Settings (Table 1 as corrected in fmu_src/README.md): free vibration from alpha(0) =
FREE_ALPHA_START with M_w = 0; forced from rest by M_w0 sin(omega t). A forced
run is sampled at T/6400 (~1 ms, T = 2 pi/omega) for its first 3 periods
(the time histories and Lissajous figures, drawn for t > 2 s as in the
paper), then at T/256 up to 110 periods: the exact solver's result does not
depend on the step, and the stroboscopic instants t = nT fall on samples.
The readings use the 100 periods after a 10-period transient.
"""

import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from ..fmi.driver import FmuRunner
from ..model.parameters import DEFAULTS, PARAMETERS
from ..noise import sigma_from_power
from ..process_pool import ProcessPool
from ..records import write_record, write_records
from ..simulation import FREE_ALPHA_START, add_measurement_noise, run_segments
from .variants import VARIANTS, variant_label, variant_parameters

# The analyses (scipy) and the figures (matplotlib) are imported where they are used: the workers, which
# only simulate, start without them, and this process imports them while the workers simulate.

EXPERIMENTS = ("free", "forced", "forced_noise")
# Table 1 parameters the figures state, in the paper's order.
STATED = ("J", "mu", "k", "alpha_0", "M_TK0", "M_TS0", "M_w0", "omega")


@dataclass(frozen=True)
class PaperConfig:
    """Sampling and length of the paper's runs.

    Attributes
    ----------
    fine_periods : int
        Forcing periods sampled finely (time histories, Lissajous figures).
    fine_per_period, coarse_per_period : int
        Samples per forcing period on the fine and the coarse grid; the
        first must be a multiple of the second (the coarse record is then a
        decimation of the fine measurement, with the same noise sigma).
    transient_periods, map_periods : int
        Periods left out as transient, and periods read after it.
    t_plot : float
        Start of the time histories and Lissajous figures, s (paper: t > 2 s).
    free_t_stop, free_step : float
        Length and step of a free-vibration run, s.
    noise_power : float
        Measurement noise power np, rad^2/Hz, at the fine sample time.
    zoom : (float, float)
        Time window of the Fig. 10 zoom, s.
    """

    fine_periods: int = 3
    fine_per_period: int = 6400
    coarse_per_period: int = 256
    transient_periods: int = 10
    map_periods: int = 100
    t_plot: float = 2.0
    free_t_stop: float = 10.0
    free_step: float = 1e-3
    noise_power: float = 5e-10
    zoom: tuple = (10.0, 10.5)

    @property
    def period(self):
        """Forcing period 2 pi / omega of Table 1, s."""
        return 2.0 * math.pi / DEFAULTS["omega"]

    @property
    def noise_sample_time(self):
        """Sample time of the noisy measurement, s: the fine step."""
        return self.period / self.fine_per_period

    @property
    def plot_window(self):
        """Time span of the forced time histories and Lissajous figures, s."""
        return self.t_plot, self.fine_periods * self.period

    @property
    def t_transient(self):
        """Start of the steady part of a forced run, s."""
        return self.transient_periods * self.period

    def forced_segments(self):
        """Communication segments (t_end, step) of a forced run."""
        T = self.period
        return [(self.fine_periods * T, T / self.fine_per_period),
                ((self.transient_periods + self.map_periods) * T, T / self.coarse_per_period)]


def _run_forced(runner, variant, config, out):
    record = run_segments(runner, variant_parameters(variant, free=False), config.forced_segments())
    noisy = add_measurement_noise(record, sigma_from_power(config.noise_power, config.noise_sample_time), seed=variant)
    records = {"forced": record, "forced_noise": noisy}
    write_records({out / _csv(variant, experiment): rec for experiment, rec in records.items()})
    return records


def _run_free(runner, variant, config, out):
    record = run_segments(runner, variant_parameters(variant, free=True), [(config.free_t_stop, config.free_step)])
    write_record(out / _csv(variant, "free"), record)
    return {"free": record}


def _csv(variant, experiment):
    return f"variant{variant}_{experiment}.csv"


def _simulate(runner, task):
    """Pool task: the records of ``(kind, variant, config, out)`` on the worker's FMU instance, written to their
    CSV files, and the seconds taken."""
    kind, variant, config, out = task
    started = time.perf_counter()
    records = (_run_forced if kind == "forced" else _run_free)(runner, variant, config, Path(out))
    return records, time.perf_counter() - started


def _read(variant, records, config):
    """``{experiment: (record, its summary entry)}`` of one task's records: their readings."""
    from threadpoolctl import threadpool_limits

    from ..analysis.experiment import forced_readings, free_readings

    entries = {}
    # One BLAS thread: the workers have the cores (process_pool._one_blas_thread says why).
    with threadpool_limits(limits=1, user_api="blas"):
        for experiment, record in records.items():
            parameters = variant_parameters(variant, free=experiment == "free")
            noise = sigma_from_power(config.noise_power, config.noise_sample_time) \
                if experiment == "forced_noise" else None
            readings = free_readings(record, parameters) if experiment == "free" else \
                forced_readings(record, parameters, parameters["omega"], config.t_transient, noise)
            entries[experiment] = (record, {"csv": _csv(variant, experiment), **readings})
    return entries


def _draw(_state, figure):
    """Pool task: draw and save ``(name, draw, rows, title, footer, out)``; its name."""
    name, draw, rows, title, footer, out = figure
    from ..plotting import phase_plane as plotting

    plotting.save(draw(rows, title, footer), Path(out) / name)
    return name


def run_paper(out_dir, fmu, config=PaperConfig(), workers=2, log=sys.stderr):
    """Simulate, analyse and draw the paper's experiment set into ``out_dir``.

    Parameters
    ----------
    out_dir : str or path-like
        Output directory (created).
    fmu : str or path-like
        The SteeringPendulum FMU.
    config : PaperConfig
        Sampling and run lengths.
    workers : int
        Processes simulating in parallel, one FMU instance each (0: all in
        this process).
    log : file
        Where progress lines go.

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tasks = [(kind, v, config, str(out)) for kind in ("forced", "free") for v in VARIANTS]  # the long runs first
    results = {}
    with ProcessPool(workers, FmuRunner, str(fmu)) as pool:
        for done, ((kind, variant, _, _), (records, seconds)) in enumerate(pool.as_completed(_simulate, tasks), 1):
            print(f"phaseplane paper: [{done}/{len(tasks)}] variant {variant} {kind}: simulated in {seconds:.1f} s",
                  file=log)
            results.update({(variant, experiment): run for experiment, run in _read(variant, records, config).items()})
    summary = {"config": asdict(config), "noise_sample_time": config.noise_sample_time,
               "runs": [{"variant": v, "experiment": e, **results[v, e][1]} for v in VARIANTS for e in EXPERIMENTS]}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "report.md").write_text(report(summary))
    # Drawing costs half as much as simulating: as many processes share it, forked now that this one has
    # matplotlib (and the rows) to give them.
    drawings = [(name, *figure, str(out)) for name, figure in figures(results, config).items()]
    with ProcessPool(workers) as pool:
        for _, name in pool.as_completed(_draw, drawings):
            print(f"phaseplane paper: wrote {name}.png and .svg", file=log)
    return summary


def _footer(extra):
    stated = ", ".join(f"{PARAMETERS[n].paper_name}={DEFAULTS[n]:g} {PARAMETERS[n].unit}" for n in STATED)
    return f"Table 1: {stated}; exact solver.\n{extra}"


def figures(results, config):
    """The four paper figures from the runs' records: by file stem, (figure function, rows, title, footer)."""
    from ..plotting import phase_plane as plotting

    sigma = sigma_from_power(config.noise_power, config.noise_sample_time)
    noise = f"np={config.noise_power:g} rad2/Hz at Ts={config.noise_sample_time * 1e3:.4f} ms, sigma={sigma:.3g} rad"
    forced_span = f"Forced M_w=Ampl sin(Omega t) from rest; time history and Lissajous figure for " \
                  f"{config.t_plot:g} s < t < {config.plot_window[1]:.2f} s;\nPoincaré maps over {config.map_periods} " \
                  f"periods after {config.t_transient:.1f} s in the (alpha, alpha_dot) plane (alpha_dot as simulated)."
    return {
        "fig10_noise": (plotting.noise_figure,
                        [_noise_row(results, v, config, f"sigma = {sigma:.2g} rad") for v in VARIANTS],
                        "Fig. 10: forced response alpha(t) with measurement noise",
                        _footer(forced_span + "\n" + noise)),
        "fig11_free": (plotting.free_figure,
                       [plotting.free_row(variant_label(v), *results[v, "free"], variant_parameters(v, free=True))
                        for v in VARIANTS],
                       "Fig. 11: free vibration, no measurement noise",
                       _footer(f"M_w=0, Alfa={FREE_ALPHA_START:g} rad, other initial state 0; "
                               f"shaded: resting band |alpha| <= Luz + T_stat/K; dotted: freeplay edges +-Luz.")),
        "fig12_forced": (plotting.forced_figure, [_forced_row(results, v, "forced", config) for v in VARIANTS],
                         "Fig. 12: forced vibration, no measurement noise", _footer(forced_span)),
        "fig13_forced_noise": (plotting.forced_figure,
                               [_forced_row(results, v, "forced_noise", config) for v in VARIANTS],
                               "Fig. 13: forced vibration with measurement noise",
                               _footer(forced_span + "\n" + noise)),
    }


def _forced_row(results, variant, experiment, config):
    from ..plotting import phase_plane as plotting

    clean = results[variant, "forced"][0] if experiment == "forced_noise" else None
    return plotting.forced_row(variant_label(variant), *results[variant, experiment],
                               variant_parameters(variant, free=False), config.plot_window, clean)


def _noise_row(results, variant, config, noise):
    record, clean = results[variant, "forced_noise"][0], results[variant, "forced"][0]
    t_from, t_to = config.plot_window
    inside = (record["time"] >= t_from) & (record["time"] <= t_to)
    return {"label": variant_label(variant), "t": record["time"][inside], "alpha": record["alpha"][inside],
            "clean": clean["alpha"][inside], "zoom": config.zoom, "noise": noise}


def report(summary):
    """report.md: the readings of the summary as Markdown tables."""
    from ..analysis.readings import map_summary

    lines = ["# The paper's experiment set (Zardecki and Debowski 2017, Figs. 10-13)", "",
             f"Table 1 parameters, exact solver. Free vibration from alpha(0) = {FREE_ALPHA_START:g} rad, "
             f"M_w = 0. Forced from rest, M_w = Ampl sin(Omega t); readings over "
             f"{summary['config']['map_periods']} periods after {summary['config']['transient_periods']} "
             f"transient periods. Noise: np = {summary['config']['noise_power']:g} rad2/Hz at "
             f"Ts = {summary['noise_sample_time']:.6g} s.", "",
             "## Forced vibration", "",
             "| variant | experiment | map | distinct | B1 [rad] | lag psi1 [rad] | THD | loop area [J] "
             "| pi M B1 sin psi1 [J] | linear model area [J] | eq.-13 residual rms | 0-1 K | energy residual |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    runs = summary["runs"]
    for run in (r for r in runs if r["experiment"] != "free"):
        r = run["readings"]
        chaos = "n/a" if r["chaos_01"] is None else f"{r['chaos_01']:.2f}"
        lines.append(f"| {run['variant']} | {run['experiment']} | {map_summary(r).split(',')[0]} "
                     f"| {r['poincare']['distinct']} | {r['first_harmonic']['amplitude']:.5g} "
                     f"| {r['first_harmonic']['phase']:.4g} | {r['thd']:.3g} | {r['loop_area']:.5g} "
                     f"| {r['loop_area_first_harmonic']:.5g} | {run['linear_model']['loop_area']:.5g} "
                     f"| {run['ellipse_eq13_residual_rms']:.3g} | {chaos} | {run['energy_residual']:.2g} |")
    lines += ["", "## Free vibration", "",
              "| variant | alpha end [rad] | stuck | stuck since [s] | resting band [rad] | inside | energy residual |",
              "|---|---|---|---|---|---|---|"]
    for run in (r for r in runs if r["experiment"] == "free"):
        rest = run["rest"]
        since = "-" if rest["t_stop"] is None else f"{rest['t_stop']:.4g}"
        lines.append(f"| {run['variant']} | {rest['alpha_end']:.4g} | {rest['stuck_end']} | {since} "
                     f"| {rest['resting_band']:.4g} | {rest['inside_band']} | {run['energy_residual']:.2g} |")
    lines += ["", "Figures: fig10_noise, fig11_free, fig12_forced, fig13_forced_noise (.png, .svg); "
              "records: variant<N>_<experiment>.csv.", ""]
    return "\n".join(lines)
