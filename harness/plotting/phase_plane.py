"""Figures of the phase-plane analyses, laid out like the paper's Figs. 10-13.

A thin layer over arrays: each ``*_panel`` function draws one picture on a
given matplotlib Axes, each ``*_figure`` function lays out one row per
variant and states its parameters in the title and footer, and
:func:`save` writes PNG and SVG whose bytes depend on the data only (fixed
SVG hash salt, no date, no software version), so that the same command
gives the same files.
"""

import textwrap
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from ..analysis.lissajous import ellipse_eq13
from ..analysis.poincare import poincare_map
from ..analysis.readings import map_summary

# Fixed salt for the ids in SVG files; without it they are random per run.
_RC = {"svg.hashsalt": "phaseplane", "font.size": 8, "axes.titlesize": 8, "lines.linewidth": 0.8}
# Most samples a line is drawn with: more cannot be seen at this size and only
# make the SVG heavy.
MAX_LINE_SAMPLES = 4000
FOOTER_Y = 0.01
# Footer font size (pt) and its line height (in); the bottom margin makes room for all its lines.
FOOTER_SIZE = 7
FOOTER_LINE = FOOTER_SIZE * 1.25 / 72
# Forcing phases of the Poincaré-map panels, rad.
MAP_PHASES = tuple(np.arange(8) * np.pi / 4)


def _thin(*arrays):
    """Every k-th sample of the arrays, k chosen so that at most MAX_LINE_SAMPLES remain."""
    step = max(1, -(-len(arrays[0]) // MAX_LINE_SAMPLES))
    return [np.asarray(a)[::step] for a in arrays]


def time_panel(ax, t, alpha, reference=None, reference_label=None, clean=None, moment=None):
    """alpha(t) in mrad; optionally a reference curve (dashed), the noise-free alpha under a noisy one, the input.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    t : array_like
        Time, s.
    alpha : array_like
        Angle, rad (drawn in mrad).
    reference : array_like, optional
        A curve in rad drawn dashed, e.g. the quasi-static response M_w/k.
    reference_label : str, optional
        Its legend entry.
    clean : array_like, optional
        The noise-free angle, rad, drawn on top of a noisy ``alpha``.
    moment : array_like, optional
        The input moment M_w, N.m, drawn on a second axis (right).
    """
    if moment is not None:
        t_m, M = _thin(t, moment)
        twin = ax.twinx()
        twin.plot(t_m, M, color="C1", lw=0.6, alpha=0.8)
        twin.set_ylabel("M_w [N.m]", color="C1")
        twin.tick_params(axis="y", colors="C1")
        ax.plot([], [], color="C1", lw=0.6, label="M_w (right)")  # its legend entry
    t, alpha, *rest = _thin(t, alpha, *(x for x in (reference, clean) if x is not None))
    ax.plot(t, 1e3 * alpha, color="C0" if clean is None else "0.6", label="alpha" if clean is None else "alpha + noise")
    if reference is not None:
        ax.plot(t, 1e3 * rest.pop(0), "--", color="C3", label=reference_label)
    if clean is not None:
        ax.plot(t, 1e3 * rest.pop(0), color="C0", label="alpha without noise")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("alpha [mrad]")
    ax.legend(loc="upper right", fontsize=6)


def phase_portrait_panel(ax, alpha, alpha_dot, band=None, dead_zone=None):
    """Phase portrait alpha_dot(alpha), with the resting band and the freeplay edges marked.

    Parameters
    ----------
    alpha, alpha_dot : array_like
        Angle, rad (drawn in mrad), and angular velocity, rad/s.
    band : float, optional
        Half-width (rad) of the band where a free motion can come to rest,
        alpha_0 + M_TS0/k; shaded.
    dead_zone : float, optional
        Freeplay alpha_0 (rad); dotted lines at +-alpha_0.
    """
    alpha, alpha_dot = _thin(alpha, alpha_dot)
    if band:
        ax.axvspan(-1e3 * band, 1e3 * band, color="C2", alpha=0.15, label="resting band")
    if dead_zone:
        for edge in (-dead_zone, dead_zone):
            ax.axvline(1e3 * edge, color="0.5", ls=":", lw=0.6)
    ax.plot(1e3 * alpha, alpha_dot, color="C0")
    ax.plot(1e3 * alpha[-1], alpha_dot[-1], "o", color="C3", ms=3, label="end")
    ax.set_xlabel("alpha [mrad]")
    ax.set_ylabel("alpha_dot [rad/s]")
    ax.legend(loc="upper right", fontsize=6)


def lissajous_panel(ax, M_w, alpha, ellipse):
    """Lissajous figure alpha(M_w) with the eq.-13 ellipse of the linear model (dashed).

    Parameters
    ----------
    M_w, alpha : array_like
        Moment, N.m, and angle, rad (drawn in mrad).
    ellipse : (float, float, float)
        (A N.m, B rad, lag rad) of the linear model's ellipse, paper eq. (13).
    """
    M_w, alpha = _thin(M_w, alpha)
    ax.plot(M_w, 1e3 * alpha, color="C0", label="response")
    w, y = ellipse_eq13(*ellipse)
    ax.plot(w, 1e3 * y, "--", color="C3", label="linear model, eq. (13)")
    ax.set_xlabel("M_w [N.m]")
    ax.set_ylabel("alpha [mrad]")
    ax.legend(loc="upper left", fontsize=6)


def poincare_panel(ax, points, phases):
    """Stroboscopic Poincaré map in the (alpha, alpha_dot) plane at several phases of the forcing.

    Parameters
    ----------
    points : array_like, shape (P, N, 2)
        ``points[i, n] = (alpha rad, alpha_dot rad/s)`` at phase i of period n,
        as :func:`phaseplane.analysis.poincare.poincare_map` returns them.
    phases : sequence of float
        The P forcing phases, rad (legend).
    """
    for i, (phase, p) in enumerate(zip(phases, np.asarray(points))):
        ax.plot(1e3 * p[:, 0], p[:, 1], ".", ms=2, color=f"C{i % 10}",
                label=f"{np.degrees(phase):.0f} deg")
    ax.set_xlabel("alpha [mrad]")
    ax.set_ylabel("alpha_dot [rad/s]")
    # beside the panel, never over its points
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=6, markerscale=2,
              title="forcing\nphase", title_fontsize=6, handletextpad=0.2)


def _wrapped(footer, width_in):
    """The footer with each line wrapped at commas/blanks to fit a figure ``width_in`` inches wide."""
    chars = int(width_in * 72 / (0.62 * FOOTER_SIZE))  # DejaVu Sans: about 0.6 em a character
    return "\n".join(textwrap.fill(line, chars) for line in footer.split("\n"))


def _grid(rows, columns, title, footer, width=3.4):
    """Figure of rows x columns panels, its title, and the footer wrapped to fit; (fig, axes, footer lines)."""
    footer = _wrapped(footer, width * columns)
    lines = footer.count("\n") + 1
    fig = Figure(figsize=(width * columns, 2.4 * rows + 0.6 + lines * FOOTER_LINE))
    axes = fig.subplots(rows, columns, squeeze=False)
    fig.suptitle(title, fontsize=9)
    fig.text(0.5, FOOTER_Y, footer, ha="center", va="bottom", fontsize=FOOTER_SIZE)
    return fig, axes, lines


def _finish(fig, axes, footer_lines, right=0.98, wspace=0.45):
    """Fixed margins (tight_layout would cost a full extra draw); legends on the first row only.

    The bottom margin holds the x labels and every line of the footer.
    """
    for ax in axes[1:].flat:
        ax.get_legend().remove()
    height = fig.get_figheight()
    footer = FOOTER_Y * height + footer_lines * FOOTER_LINE
    fig.subplots_adjust(left=0.08, right=right, wspace=wspace, hspace=0.6,
                        top=1 - 0.8 / height, bottom=(footer + 0.45) / height)
    return fig


def noise_figure(rows, title, footer):
    """Fig. 10: time histories with measurement noise, one row per variant, a zoom beside each.

    Parameters
    ----------
    rows : list of dict
        Per variant: ``label`` (str), ``t`` (s), ``alpha`` (noisy, rad),
        ``clean`` (rad), ``zoom`` ((t_from, t_to) s), ``noise`` (str, the noise level).
    title, footer : str
        Figure title and the parameters line.
    """
    with matplotlib.rc_context(_RC):
        fig, axes, lines = _grid(len(rows), 2, title, footer)
        for row, (full, zoom) in zip(rows, axes):
            time_panel(full, row["t"], row["alpha"], clean=row["clean"])
            full.set_title(row["label"])
            inside = (row["t"] >= row["zoom"][0]) & (row["t"] <= row["zoom"][1])
            time_panel(zoom, row["t"][inside], row["alpha"][inside], clean=row["clean"][inside])
            zoom.set_title(f"zoom {row['zoom'][0]:g}-{row['zoom'][1]:g} s, {row['noise']}")
        return _finish(fig, axes, lines)


def free_figure(rows, title, footer):
    """Fig. 11: free vibration, one row per variant: alpha(t) and the phase portrait.

    Parameters
    ----------
    rows : list of dict
        Per variant: ``label``, ``t`` (s), ``alpha`` (rad), ``alpha_dot``
        (rad/s), ``band`` and ``dead_zone`` (rad, or None), ``reading`` (str),
        optionally ``M_w`` (N.m: an input, drawn beside alpha).
    title, footer : str
        Figure title and the parameters line.
    """
    with matplotlib.rc_context(_RC):
        fig, axes, lines = _grid(len(rows), 2, title, footer)
        for row, (history, portrait) in zip(rows, axes):
            time_panel(history, row["t"], row["alpha"], moment=row.get("M_w"))
            history.set_title(row["label"])
            phase_portrait_panel(portrait, row["alpha"], row["alpha_dot"], row["band"], row["dead_zone"])
            portrait.set_title(row["reading"])
        # room for the input's axis on the right of the time histories
        return _finish(fig, axes, lines, wspace=0.7 if any(row.get("M_w") is not None for row in rows) else 0.45)


def forced_figure(rows, title, footer):
    """Figs. 12 and 13: forced vibration, one row per variant: alpha(t), Lissajous figure, Poincaré map.

    Parameters
    ----------
    rows : list of dict
        Per variant: ``label``; ``t`` (s), ``alpha`` (rad), ``static`` (the
        quasi-static response M_w/k, rad), ``clean`` (noise-free alpha or
        None) for the time history; ``M_w`` (N.m) with ``alpha`` for the
        Lissajous figure; ``ellipse`` (A, B, lag); ``poincare`` (P, N, 2) and
        ``phases``; ``lissajous_reading`` and ``map_reading`` (str).
    title, footer : str
        Figure title and the parameters line.
    """
    with matplotlib.rc_context(_RC):
        fig, axes, lines = _grid(len(rows), 3, title, footer, width=3.6)
        for row, (history, figure, strobe) in zip(rows, axes):
            time_panel(history, row["t"], row["alpha"], row["static"], "M_w/k", row["clean"])
            history.set_title(row["label"])
            lissajous_panel(figure, row["M_w"], row["alpha"], row["ellipse"])
            figure.set_title(row["lissajous_reading"])
            poincare_panel(strobe, row["poincare"], row["phases"])
            strobe.set_title(row["map_reading"])
        return _finish(fig, axes, lines, right=0.92)


def save(fig, stem, dpi=110):
    """Write ``stem``.png and ``stem``.svg, byte-for-byte reproducible.

    Returns
    -------
    list of pathlib.Path
        The two files.
    """
    stem = Path(stem)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    with matplotlib.rc_context(_RC):
        fig.savefig(paths[0], dpi=dpi, metadata={"Software": None})
        fig.savefig(paths[1], metadata={"Date": None, "Creator": None})
    return paths


# --- rows of the figures, from records and their readings ---------------------------

def free_row(label, record, entry, parameters):
    """One row of a two-panel figure: alpha(t) (and the input, if any) and the phase portrait, the resting state read."""
    rest = entry["rest"]
    state = f"stuck at {rest['alpha_end'] * 1e3:.2f} mrad\nfrom t = {rest['t_stop']:.2f} s" if rest["stuck_end"] \
        else f"still moving at the end,\nalpha = {rest['alpha_end'] * 1e3:.3f} mrad"
    band = rest["resting_band"] if parameters["M_TS0"] > 0 else None
    return {"label": label, "t": record["time"], "alpha": record["alpha"],
            "alpha_dot": record["alpha_dot"], "band": band, "dead_zone": parameters["alpha_0"] or None,
            "M_w": record["M_w"] if np.any(record["M_w"]) else None, "reading": f"phase portrait: {state}"}


def forced_row(label, record, entry, parameters, window, clean=None):
    """One row of a forced figure: alpha(t) and Lissajous figure over ``window``, Poincaré map of the steady part.

    The map is sampled at the forcing's phases as the readings found them
    (their omega, phase-zero instant t0 and end of the transient).

    Parameters
    ----------
    label : str
        Row title.
    record : dict of numpy.ndarray
        The forced record (``alpha_dot`` as simulated).
    entry : dict
        Its :func:`phaseplane.analysis.experiment.forced_readings`.
    parameters : dict
        FMU start values (k for the quasi-static response M_w/k).
    window : (float, float)
        Time span of the time history and Lissajous figure, s.
    clean : dict of numpy.ndarray, optional
        The noise-free record under a noisy one.
    """
    readings, linear = entry["readings"], entry["linear_model"]
    t = record["time"]
    inside = (t >= window[0]) & (t <= window[1])
    strobe = poincare_map(t, record["alpha"], record["alpha_dot"], readings["omega"],
                          t_transient=readings["t_transient"], phases=MAP_PHASES, t0=readings["poincare"]["t0"])
    return {"label": label, "t": t[inside], "alpha": record["alpha"][inside],
            "static": record["M_w"][inside] / parameters["k"], "clean": None if clean is None else clean["alpha"][inside],
            "M_w": record["M_w"][inside],
            "ellipse": (linear["forcing_amplitude"], linear["amplitude"], linear["phase"]),
            "poincare": strobe, "phases": MAP_PHASES,
            "lissajous_reading": f"loop area {readings['loop_area']:.3g} J/cycle\npi M B1 sin psi1 = "
                                 f"{readings['loop_area_first_harmonic']:.3g} J",
            "map_reading": f"map: {map_summary(readings)}\nafter t = {readings['t_transient']:.3g} s, "
                           f"{len(readings['poincare']['points'])} periods"}
