"""Frequency response of the first harmonic: ``phaseplane freqresp``.

For each forcing amplitude M_w0 and angular frequency omega, one forced run
(on the Dask path of :mod:`harness.sweep`) gives the first harmonic of alpha,
B1 sin(omega t - lag). B1/M_w0 and the lag against omega, one curve per
amplitude, are the describing-function view of the nonlinear variants: the
curves of a linear system coincide, and coincide with eq. (17),

    G(j omega) = G0 / ((j omega/omega_0)^2 + 2 xi j omega/omega_0 + 1),
    G0 = 1/k,  omega_0 = sqrt(k/J),  xi = mu / (2 sqrt(J k)),

which every plot overlays.
"""

import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv

from .sweep import (RunSettings, add_study_options, client_from_args, execute, float_list, fmu_guid, make_run,
                    model_values, run_settings, run_task)


def linear_response(omega, J, mu, k):
    """Gain and phase lag of the linear transfer function G(j omega) of eq. (17).

    Parameters
    ----------
    omega : float or array_like
        Forcing angular frequency, rad/s.
    J : float
        Moment of inertia, kg.m2.
    mu : float
        Viscous damping coefficient, N.m.s/rad.
    k : float
        Stiffness, N.m/rad, > 0.

    Returns
    -------
    gain : float or ndarray
        |G(j omega)|, rad/N.m.
    lag : float or ndarray
        -arg G(j omega) in [0, pi], rad: the lag of alpha behind M_w.
    """
    omega_0, xi = math.sqrt(k / J), 0.5 * mu / math.sqrt(J * k)
    s = 1j * np.asarray(omega, dtype=float) / omega_0
    G = (1.0 / k) / (s**2 + 2.0 * xi * s + 1.0)
    return np.abs(G), -np.angle(G)


def frequency_response(fmu_path, omegas, amplitudes, values=None, settings=RunSettings(), client=None,
                       progress=False):
    """First harmonic of alpha for every (M_w0, omega), with eq. (17) alongside.

    Parameters
    ----------
    fmu_path : path-like
        The SteeringPendulum FMU.
    omegas : sequence of float
        Forcing angular frequencies, rad/s, > 0.
    amplitudes : sequence of float
        Forcing amplitudes M_w0, N.m, non-zero.
    values : dict, optional
        Other parameter values (FMU, Table 1 or noise names), not M_w0 or omega.
    settings : RunSettings
    client : distributed.Client, optional
        Where to run (None: serially in this process).
    progress : bool
        Progress bar on stderr.

    Returns
    -------
    rows : list of dict
        Per run, by amplitude then frequency: ``M_w0`` N.m, ``omega`` rad/s,
        ``amplitude`` B1 rad, ``gain`` B1/M_w0 rad/N.m, ``phase`` lag rad,
        ``linear_gain`` and ``linear_phase`` of eq. (17), ``thd``,
        ``map_classification``, ``error``.
    parameters : dict
        The FMU parameters common to all runs (M_w0 and omega left out).
    """
    if any(a == 0 for a in amplitudes):
        raise ValueError("amplitudes M_w0 must be non-zero: the gain is B1/M_w0")
    guid = fmu_guid(fmu_path)
    runs = [make_run({**(values or {}), "M_w0": a, "omega": w}, settings, guid)
            for a in amplitudes for w in omegas]
    readings = dict(execute(runs, run_task, client, progress, fmu_path=str(fmu_path)))
    rows = []
    for run in runs:
        p, r = run.parameters, readings[run.key]
        gain, lag = linear_response(p["omega"], p["J"], p["mu"], p["k"])
        rows.append({"M_w0": p["M_w0"], "omega": p["omega"], "amplitude": r["amplitude"],
                     "gain": r["amplitude"] / abs(p["M_w0"]), "phase": r["phase"], "linear_gain": float(gain),
                     "linear_phase": float(lag), "thd": r["thd"], "map_classification": r["map_classification"],
                     "error": r["error"]})
    common = {name: value for name, value in runs[0].parameters.items() if name not in ("M_w0", "omega")}
    return rows, common


def write_outputs(rows, parameters, out_dir):
    """``freqresp.csv``, ``freqresp.json`` and ``freqresp.png`` in ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"freqresp.{ext}" for ext in ("csv", "json", "png")]
    pacsv.write_csv(pa.Table.from_pylist(rows), paths[0])
    J, mu, k = parameters["J"], parameters["mu"], parameters["k"]
    linear = {"G0": 1.0 / k, "omega_0": math.sqrt(k / J), "xi": 0.5 * mu / math.sqrt(J * k)}
    paths[1].write_text(json.dumps({"parameters": parameters, "linear": linear, "rows": rows}, indent=1))
    plot(rows, parameters, paths[2])
    return paths


def plot(rows, parameters, path):
    """Gain and phase lag against omega, one curve per M_w0, eq. (17) dashed (PNG)."""
    from matplotlib.figure import Figure  # no pyplot: no display or backend needed

    fig = Figure(figsize=(6.0, 5.5), layout="constrained")
    ax_gain, ax_phase = fig.subplots(2, 1, sharex=True)
    for amplitude in sorted({row["M_w0"] for row in rows}):
        curve = [row for row in rows if row["M_w0"] == amplitude]
        omega = [row["omega"] for row in curve]
        ax_gain.loglog(omega, [row["gain"] for row in curve], "o-", ms=3, label=f"M_w0 = {amplitude:g} N.m")
        ax_phase.semilogx(omega, [row["phase"] for row in curve], "o-", ms=3)
    omegas = [row["omega"] for row in rows]
    fine = np.geomspace(min(omegas), max(omegas), 400)
    gain, lag = linear_response(fine, parameters["J"], parameters["mu"], parameters["k"])
    ax_gain.loglog(fine, gain, "k--", lw=1, label="linear G(jω), eq. (17)")
    ax_phase.semilogx(fine, lag, "k--", lw=1)
    ax_gain.set(ylabel="B1 / M_w0 (rad/N.m)", title="First harmonic of alpha")
    ax_phase.set(xlabel="ω (rad/s)", ylabel="phase lag (rad)")
    ax_gain.legend(fontsize=8)
    fig.savefig(path, dpi=100)


def register(subparsers):
    parser = subparsers.add_parser(
        "freqresp", help="first-harmonic amplitude and phase against forcing frequency, with eq. (17)",
        description="Amplitude and phase lag of the first harmonic of alpha against the forcing frequency, "
                    "for several amplitudes M_w0 (the describing-function view), with the linear transfer "
                    "function G(jω) of eq. (17) overlaid; writes freqresp.csv, .json and .png to DIR.")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory of the results")
    parser.add_argument("--omega", type=float_list, metavar="W1,W2,...",
                        help="forcing angular frequencies, rad/s (instead of the range options)")
    parser.add_argument("--omega-min", type=float, default=2.0, help="lowest frequency, rad/s (default 2)")
    parser.add_argument("--omega-max", type=float, default=40.0, help="highest frequency, rad/s (default 40)")
    parser.add_argument("--n-omega", type=int, default=40, help="frequencies, log-spaced (default 40)")
    parser.add_argument("--amplitudes", type=float_list, default=[0.5, 1.0, 2.0], metavar="A1,A2,...",
                        help="forcing amplitudes M_w0, N.m (default 0.5,1,2)")
    add_study_options(parser, "steady forcing periods analysed per run")
    parser.set_defaults(func=main)


def main(args):
    from .cli import UsageError, fmu_path

    omegas = args.omega
    if omegas is None:
        if not (0 < args.omega_min <= args.omega_max and args.n_omega >= 1):
            raise UsageError("need 0 < --omega-min <= --omega-max and --n-omega >= 1")
        omegas = np.geomspace(args.omega_min, args.omega_max, args.n_omega).tolist()
    path = fmu_path(args.fmu)
    with client_from_args(args) as client:
        rows, parameters = frequency_response(path, omegas, args.amplitudes, model_values(args),
                                              run_settings(args), client, progress=not args.no_progress)
    paths = write_outputs(rows, parameters, args.out)
    print(f"{len(rows)} runs; wrote {', '.join(map(str, paths))}")
    return 0
