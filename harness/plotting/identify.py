"""Figure of an identification: the record against the fitted model (PNG)."""

from matplotlib.figure import Figure

from .phase_plane import time_panel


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
