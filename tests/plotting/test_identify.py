"""plotting.identify: the identification's and the diagnosis's figures draw the record and the fitted models.

The fitted models here are linear, started off zero with no moment: their
angle is the free oscillator's closed form, computed here.
"""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.image import imread

from phaseplane.identification.diagnose import MODELS
from phaseplane.plotting.identify import diagnosis_plot, diagnosis_row, identification_plot

J, MU, K, A0 = 0.5, 0.5, 100.0, 0.02
T = np.linspace(0.0, 2.0, 1001)
M = np.zeros_like(T)


def _free_decay(t, a0=A0):
    w0, zeta = math.sqrt(K / J), MU / (2 * math.sqrt(J * K))
    wd = w0 * math.sqrt(1 - zeta**2)
    return np.exp(-zeta * w0 * t) * a0 * (np.cos(wd * t) + zeta * w0 / wd * np.sin(wd * t))


def _model(a0, chi2):
    return {"estimates": {"J": J, "mu": MU, "k": K, "alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0},
            "initial_state": {"estimates": {"alpha_start": a0, "alpha_dot_start": 0.0}}, "chi2": chi2}


# Each model started from its own angle, so that each panel's curve tells which model it drew.
STARTS = {name: A0 * (1 + 0.25 * i) for i, name in enumerate(MODELS)}
REPORT = {
    "freeplay": True, "dry_friction": None,
    "confidence": {"freeplay": 0.97, "dry_friction": None},
    "evidence": {"best_model": "friction", "fitted_samples": 1000, "input": {"kind": "held"},
                 "models": {name: _model(a0, 2000.0 + i) for i, (name, a0) in enumerate(STARTS.items())}},
}


def test_the_identification_figure_is_a_png_of_its_size(tmp_path):
    alpha = _free_decay(T)
    identification_plot(tmp_path / "fit.png", T, M, alpha, 0.9 * alpha)
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert imread(tmp_path / "fit.png").shape[:2] == (6 * 80, 9 * 80)  # 9 x 6 in at 80 dpi


def test_the_diagnosis_row_draws_the_record_and_each_models_fitted_angle():
    alpha = _free_decay(T, 0.8 * A0)
    axes = Figure().subplots(1, 5)
    diagnosis_row(axes, T, M, alpha, REPORT, label="variant 4: ")
    np.testing.assert_allclose(axes[0].lines[0].get_ydata(), 1e3 * alpha)
    title = axes[0].get_title(loc="left")
    assert title.startswith("variant 4: record")
    assert "freeplay present (0.97)" in title and "dry friction undecided" in title
    for ax, (i, name) in zip(axes[1:], enumerate(MODELS)):
        fitted = ax.lines[1].get_ydata()
        np.testing.assert_allclose(fitted, 1e3 * _free_decay(T, STARTS[name]), rtol=0, atol=1e-9)
        assert ax.get_title(loc="left").startswith(f"{name} model: chi2/N = {(2000 + i) / 1000:.3g}")
        assert ("best by BIC" in ax.get_title(loc="left")) == (name == "friction")
        assert ax.get_xlabel() == "M_w [N.m]" and ax.get_ylabel() == "alpha [mrad]"


def test_the_diagnosis_figure_is_a_png_of_its_size(tmp_path):
    diagnosis_plot(tmp_path / "diagnosis.png", T, M, _free_decay(T), REPORT)
    assert imread(tmp_path / "diagnosis.png").shape[:2] == (pytest.approx(3.2 * 80, abs=1), 15 * 80)
