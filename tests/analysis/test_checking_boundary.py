"""analyze() checks each value it is given once, at its boundary; the readings it calls take checked values."""

import collections

import numpy as np

from phaseplane import _validate
from phaseplane.analysis.readings import analyze

CHECKS = ("number", "finite", "positive", "nonnegative", "count", "signal", "record", "same_length", "points")


def _counted(monkeypatch):
    calls = collections.Counter()
    for name in CHECKS:
        def check(*args, _name=name, _check=getattr(_validate, name), **kwargs):
            calls[_name] += 1
            return _check(*args, **kwargs)
        monkeypatch.setattr(_validate, name, check)
    return calls


def test_each_given_value_is_checked_once(monkeypatch):
    t = np.arange(0.0, 120.0, 0.02)
    M_w = np.sin(2.0 * t)
    alpha = 0.3 * np.sin(2.0 * t - 0.4) + np.random.default_rng(0).normal(0.0, 1e-4, t.size)
    calls = _counted(monkeypatch)
    readings = analyze(t, M_w, alpha, omega=2.0, t_transient=10.0, noise_sigma=1e-4)
    assert readings["poincare"]["classification"] == "period-1"
    # omega, t_transient, noise_sigma; n_harmonics and max_period; the record by prepare_record, no array check
    assert calls == {"positive": 1, "finite": 1, "nonnegative": 1, "count": 2}
