"""Figures of an identification (the record against the fitted model) and of a diagnosis (PNG)."""

import matplotlib
from matplotlib.figure import Figure

from ..identification.diagnose import MODELS
from ..identification.estimate import fitted_angle
from .phase_plane import _RC, _thin, time_panel

_CALLS = {True: "present", False: "absent", None: "undecided"}


def identification_plot(path, t, M, alpha, fitted):
    """PNG of the record against the fitted model: angle and residual in time, and the Lissajous figure.

    Parameters
    ----------
    path : str or path-like
        The PNG file.
    t, M, alpha, fitted : numpy.ndarray
        Times (s), moment (N.m), recorded and fitted angle (rad).
    """
    fig = Figure(figsize=(9, 6), layout="constrained")
    grid = fig.add_gridspec(2, 2)
    time_panel(fig.add_subplot(grid[0, :]), t, alpha, reference=fitted, reference_label="fitted model")
    ax = fig.add_subplot(grid[1, 0])
    ax.plot(t, 1e3 * (alpha - fitted), lw=0.4, color="C0")
    ax.set(xlabel="t [s]", ylabel="residual [mrad]")
    ax = fig.add_subplot(grid[1, 1])
    ax.plot(M, 1e3 * alpha, ".", ms=1.0, color="0.6", label="record")
    ax.plot(M, 1e3 * fitted, lw=0.5, color="C3", label="fitted model")
    ax.set(xlabel="M_w [N.m]", ylabel="alpha [mrad]", title="Lissajous figure")
    ax.legend(loc="upper left", fontsize=6)
    fig.savefig(path, dpi=80, metadata={"Software": None})


def diagnosis_row(axes, t, M, alpha, report, label=""):
    """One record's Lissajous figure (first Axes) beside the four fitted models' over it (the next four).

    Parameters
    ----------
    axes : sequence of 5 matplotlib.axes.Axes
    t, M, alpha : numpy.ndarray
        The record: s, N.m, rad.
    report : dict
        What :func:`phaseplane.identification.diagnose.diagnose` returned for it.
    label : str
        Prefix of the first panel's title (e.g. the variant).
    """
    evidence, confidence = report["evidence"], report["confidence"]
    calls = "\n".join(f"{effect.replace('_', ' ')} {_CALLS[report[effect]]}"
                       + ("" if confidence[effect] is None else f" ({confidence[effect]:.2f})")
                       for effect in ("freeplay", "dry_friction"))
    M_thin, alpha_thin = _thin(M, alpha)
    axes[0].plot(M_thin, 1e3 * alpha_thin, lw=0.4, color="C0")
    axes[0].set_title(f"{label}record\n{calls}", loc="left")
    for ax, name in zip(axes[1:], MODELS):
        model = evidence["models"][name]
        ax.plot(M_thin, 1e3 * alpha_thin, lw=0.4, color="0.75")
        angle = fitted_angle({**model, "record": {"input": evidence["input"]}}, t, M)  # the fits' input model
        ax.plot(*_thin(M, 1e3 * angle), lw=0.5, color="C3" if name == evidence["best_model"]
                else "C1")
        best = "\nbest by BIC" if name == evidence["best_model"] else "\n"
        ax.set_title(f"{name} model: chi2/N = {model['chi2'] / evidence['fitted_samples']:.3g}{best}", loc="left")
    for ax in axes:
        ax.set(xlabel="M_w [N.m]", ylabel="alpha [mrad]")


def diagnosis_plot(path, t, M, alpha, report):
    """PNG of a diagnosis: the record's Lissajous figure beside the four fitted models' (see :func:`diagnosis_row`)."""
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(15, 3.2), layout="constrained")
        diagnosis_row(fig.subplots(1, 5), t, M, alpha, report)
        fig.savefig(path, dpi=80, metadata={"Software": None})
