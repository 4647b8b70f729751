"""Figures of the studies: sweep heat maps, frequency responses, orbit diagrams (PNG).

No pyplot: each figure is a :class:`matplotlib.figure.Figure` written to a
file, so nothing here touches the user's matplotlib backend or state.
"""

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, MaxNLocator

from .. import parameters as names
from ..analysis.linear_model import linear_response
from ..model.parameters import INPUTS, PARAMETERS


# Units of the sweep's readings (phaseplane.studies.runs.READINGS); "-" = dimensionless.
READING_UNITS = {"amplitude": "rad", "phase": "rad", "loop_area": "J", "map_period": "-", "thd": "-",
                 "max_abs_alpha": "rad", "stick_fraction": "-"}
# Ticks per heat-map axis at most: more overlap at this size.
MAX_TICKS = 6


def _unit(name):
    """Unit of a swept name (FMU, Table 1 or noise name) or of a reading, for axis labels."""
    if name in READING_UNITS:
        return READING_UNITS[name]
    if name in names.NOISE_NAMES:
        return {"np": "rad2/Hz", "sigma": "rad"}[name]
    fmu_name = next(iter(names.resolve({name: 0.0})[0]))
    return ({**PARAMETERS, **INPUTS}[fmu_name].unit) or "-"


def _label(name):
    return f"{name} [{_unit(name)}]"


def sweep_heatmap(table, reading, x, y, varied, path):
    """Heat map PNG of ``reading`` over the swept names ``x`` and ``y``, axes and colour bar with units.

    ``varied`` are all the swept names. Each cell is the mean over the runs
    that fall in it (over the other swept names, or the samples of a random
    sweep): cells are the distinct values when there are at most 40 of each
    (a grid), else 20 equal bins per axis. A reading that takes one value
    everywhere is said in words, not drawn against a meaningless colour bar.
    Returns the Figure (also written to ``path``).
    """
    data = {name: np.asarray(table.column(name).to_pylist(), dtype=float) for name in (x, y, reading)}
    keep = np.isfinite(data[reading])
    (x_edges, x_index), (y_edges, y_index) = (_cells(data[name][keep]) for name in (x, y))
    total = np.zeros((len(y_edges) - 1, len(x_edges) - 1))
    count = np.zeros_like(total)
    np.add.at(total, (y_index, x_index), data[reading][keep])
    np.add.at(count, (y_index, x_index), 1.0)
    with np.errstate(invalid="ignore"):
        mean = np.ma.masked_invalid(total / count)
    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    others = [name for name in varied if name not in (x, y)]
    title = f"{reading} [{_unit(reading)}]" + (f" (mean over {', '.join(others)})" if others else "")
    values = mean.compressed()
    if values.size and np.ptp(values) <= 1e-12 * max(1.0, float(np.max(np.abs(values)))):
        ax.pcolormesh(x_edges, y_edges, np.ma.masked_where(mean.mask, np.ones(mean.shape)), shading="flat",
                      cmap="Greys", vmin=0.0, vmax=8.0)  # the cells that have a value, in light grey
        ax.text(0.5, 0.5, f"{reading} = {values[0]:.6g} everywhere", transform=ax.transAxes, ha="center",
                va="center", fontsize=11, bbox={"facecolor": "white", "edgecolor": "0.5"})
    else:
        mesh = ax.pcolormesh(x_edges, y_edges, mean, shading="flat", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=f"{reading} [{_unit(reading)}]")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(MAX_TICKS))
        axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    ax.set(xlabel=_label(x), ylabel=_label(y), title=title)
    fig.savefig(path, dpi=100)
    return fig


def _cells(values):
    """(cell edges, cell index of each value) of one heat-map axis."""
    centres = np.unique(values)
    if len(centres) > 40:
        edges = np.linspace(values.min(), values.max(), 21)
        return edges, np.clip(np.searchsorted(edges, values, side="right") - 1, 0, 19)
    if len(centres) == 1:
        half = 0.5 * max(abs(centres[0]), 1.0)
        return np.array([centres[0] - half, centres[0] + half]), np.zeros(len(values), dtype=int)
    middle = 0.5 * (centres[1:] + centres[:-1])
    edges = np.concatenate([[2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]])
    return edges, np.searchsorted(centres, values)


def frequency_response_plot(table, parameters, path):
    """Gain and phase lag against omega, one curve per M_w0, eq. (17) dashed (PNG)."""
    fig = Figure(figsize=(6.0, 5.5), layout="constrained")
    ax_gain, ax_phase = fig.subplots(2, 1, sharex=True)
    rows = table.to_pylist()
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


def orbit_plot(table, name, unit, path):
    """Map alpha against the stepped value, one colour per branch (PNG)."""
    fig = Figure(figsize=(6.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    rows = table.to_pylist()
    for label, marker in (("up", "o"), ("down", "x")):
        points = [(row["value"], row["alpha"]) for row in rows if row["branch"] == label]
        if points:
            ax.plot(*zip(*points), marker, ms=2, ls="none", alpha=0.6, label=f"{label}")
    ax.set(xlabel=f"{name} ({unit})", ylabel="alpha at the strobe phase (rad)", title="Orbit diagram")
    ax.legend(title="values stepped", fontsize=8)
    fig.savefig(path, dpi=100)
