"""phaseplane.plotting.phase_plane: panels draw the data they are given, files are byte-for-byte reproducible."""

import math

import numpy as np

from phaseplane.plotting import phase_plane as plotting

T = np.linspace(0.0, 4 * math.pi, 2001)
A, B, LAG = 1.0, 0.01, 0.3


def forced_row():
    alpha = B * np.sin(T - LAG)
    phases = (0.0, math.pi / 2)
    strobe = np.array([[[B * math.sin(p - LAG), B * math.cos(p - LAG)]] * 3 for p in phases])
    return {"label": "row", "t": T, "alpha": alpha, "static": A * np.sin(T) / 100, "clean": None,
            "M_w": A * np.sin(T), "ellipse": (A, B, LAG), "poincare": strobe, "phases": phases,
            "lissajous_reading": "loop", "map_reading": "map"}


def test_forced_figure_layout_and_ellipse():
    fig = plotting.forced_figure([forced_row()] * 4, "Fig. 12", "Table 1: K=100 N.m/rad")
    axes = fig.axes
    assert len(axes) == 12
    texts = [t.get_text() for t in fig.texts]
    assert "Table 1: K=100 N.m/rad" in texts
    lissajous = axes[1]
    ellipse = lissajous.get_lines()[1]  # drawn in mrad, eq. (13) curve of (A, B, LAG)
    w, y = ellipse.get_xdata(), ellipse.get_ydata() / 1e3
    s = math.sin(LAG)
    residual = (y / (B * s)) ** 2 - 2 * y * w * math.cos(LAG) / (B * A * s**2) + (w / (A * s)) ** 2 - 1
    assert np.max(np.abs(residual)) < 1e-9
    strobe = axes[2].get_lines()
    assert len(strobe) == 2 and np.allclose(strobe[1].get_xdata(), 1e3 * B * math.sin(math.pi / 2 - LAG))


def test_long_lines_are_thinned():
    t = np.linspace(0.0, 1.0, 100001)
    fig = plotting.free_figure([{"label": "free", "t": t, "alpha": np.exp(-t), "alpha_dot": -np.exp(-t),
                                 "band": 0.012, "dead_zone": 0.01, "reading": "stuck"}], "Fig. 11", "p")
    assert len(fig.axes) == 2
    assert len(fig.axes[0].get_lines()[0].get_xdata()) <= plotting.MAX_LINE_SAMPLES


def test_same_figure_same_bytes(tmp_path):
    paths = []
    for name in ("a", "b"):
        fig = plotting.noise_figure([{"label": "v", "t": T, "alpha": np.sin(T) + 0.01, "clean": np.sin(T),
                                      "zoom": (1.0, 2.0), "noise": "sigma"}], "Fig. 10", "np")
        paths.append(plotting.save(fig, tmp_path / name))
    for a, b in zip(*paths):
        assert a.read_bytes() == b.read_bytes(), a.name
    assert paths[0][1].read_text().count("<svg") == 1


def test_poincare_legend_lies_beside_the_panel_and_the_footer_fits():
    footer = "Parameters: " + ", ".join(f"p{i}=0.{i}" for i in range(60))  # one long line
    fig = plotting.forced_figure([forced_row()], "Fig. 12", footer)
    fig.canvas.draw()
    strobe = fig.axes[2]
    legend = strobe.get_legend().get_window_extent()
    assert legend.x0 >= strobe.get_window_extent().x1  # right of the map, over none of its points
    width = fig.get_figwidth() * fig.dpi
    text = next(t for t in fig.texts if t.get_text().startswith("Parameters"))
    box = text.get_window_extent()
    assert box.x0 >= 0 and box.x1 <= width and box.y0 >= 0  # wrapped inside the figure, not clipped
    assert "\n" in text.get_text() and text.get_fontsize() >= 7
    assert box.y1 < min(ax.get_window_extent().y0 for ax in fig.axes)  # below every panel


def test_two_panel_figure_shows_the_input_when_given():
    t = np.linspace(0.0, 10.0, 1001)
    row = {"label": "run", "t": t, "alpha": 0.01 * np.sin(t), "alpha_dot": 0.01 * np.cos(t), "band": None,
           "dead_zone": None, "M_w": 0.5 * np.exp(-t), "reading": "moving"}
    fig = plotting.free_figure([row], "run: M_ext measured", "p")
    moment = [ax for ax in fig.axes if ax.get_ylabel() == "M_w [N.m]"]
    assert len(moment) == 1 and np.allclose(moment[0].get_lines()[0].get_ydata(), 0.5 * np.exp(-t[::1]))
