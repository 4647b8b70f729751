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
