"""identification.compiled: the model's exact solver compiled with numba, its cache, and the plain fallback.

The answer checked is the free linear oscillator's closed form
alpha(t) = exp(-zeta w0 t) (a0 cos(wd t) + zeta w0 a0 / wd sin(wd t)),
with no freeplay and no friction (one linear ODE throughout).
"""

import math
import sys

import numpy as np
import pytest

from phaseplane.identification import compiled
from phaseplane.model.parameters import DEFAULTS

J, MU, K, A0 = 0.5, 0.5, 100.0, 0.05
GENERATOR = (0.0, DEFAULTS["omega"], DEFAULTS["phi"], DEFAULTS["luz_gen"])  # M_w0 = 0: the record's M only


def _free_decay(t):
    w0 = math.sqrt(K / J)
    zeta = MU / (2 * math.sqrt(J * K))
    wd = w0 * math.sqrt(1 - zeta**2)
    return np.exp(-zeta * w0 * t) * (A0 * np.cos(wd * t) + zeta * w0 * A0 / wd * np.sin(wd * t))


def _run(exact, t):
    alpha = np.empty(t.size)
    done = exact.run_held(exact.model(J, MU, K, 0.0, 0.0, 0.0), GENERATOR, A0, 0.0, t, np.zeros(t.size), alpha)
    assert done == t.size
    return alpha


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """solver() loaded anew, into a cache folder of its own."""
    monkeypatch.setenv("PHASEPLANE_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled, "_SOLVER", None)
    return tmp_path


def test_the_compiled_solver_gives_the_free_oscillators_closed_form():
    pytest.importorskip("numba")
    t = np.linspace(0.0, 3.0, 3001)
    exact = compiled.solver()
    assert exact.__name__ != "phaseplane.model.exact"  # the private, compiled copy
    assert type(exact.run_held).__name__ == "CPUDispatcher"
    np.testing.assert_allclose(_run(exact, t), _free_decay(t), rtol=0, atol=1e-12 * A0)


def test_the_copy_is_keyed_by_the_sources_and_written_once(fresh, capsys):
    pytest.importorskip("numba")
    first = compiled._load()
    assert "compiling the model's solver with numba" in capsys.readouterr().err
    (folder,) = (fresh / "numba").iterdir()
    assert folder.name == first.__name__.split(".")[0]
    assert sorted(p.name for p in folder.glob("*.py")) == sorted(f"{m}.py" for m in ("__init__", *compiled.SOLVER_MODULES))
    compiled._load()
    assert capsys.readouterr().err == ""  # found in the cache: no second copy, no message


def test_without_numba_the_plain_solver_runs_and_says_once_how_to_get_the_compiled_one(fresh, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba: ModuleNotFoundError
    exact = compiled.solver()
    assert exact.__name__ == "phaseplane.model.exact"
    assert compiled.solver() is exact
    message = capsys.readouterr().err
    assert message.count("numba is not installed") == 1
    assert "pip install 'phaseplane[identification]'" in message
    t = np.linspace(0.0, 1.0, 501)
    np.testing.assert_allclose(_run(exact, t), _free_decay(t), rtol=0, atol=1e-12 * A0)
    assert not (fresh / "numba").exists()  # nothing compiled, nothing written
