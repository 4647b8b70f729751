"""The compiled simulator of a record: the FMU's answer through fmpy, on random systems of every variant."""

import numpy as np
import pytest

from phaseplane.fmi.fresh_process import run_isolated
from phaseplane.identification.simulator import simulate_record
from phaseplane.model import exact
from phaseplane.model.model import StepError
from phaseplane.model.parameters import ParameterError

STEP = 2e-3
VARIANTS = {1: ("alpha_0", "M_TK0", "M_TS0"), 2: ("M_TK0", "M_TS0"), 3: ("alpha_0",), 4: ()}


def random_case(rng, variant):
    """Parameters drawn around Table 1, the variant's effects switched off, a random input and start."""
    params = {"J": rng.uniform(0.2, 1.0), "mu": rng.uniform(0.05, 1.5), "k": rng.uniform(50.0, 200.0),
              "alpha_0": rng.uniform(0.002, 0.02), "M_TK0": rng.uniform(0.05, 0.4)}
    params["M_TS0"] = params["M_TK0"] * rng.uniform(1.0, 1.6)
    params.update(dict.fromkeys(VARIANTS[variant], 0.0))
    n = round(rng.uniform(1.0, 2.0) / STEP)
    t = STEP * np.arange(n + 1)
    omegas = rng.uniform(2.0, 40.0, 3)
    M = rng.uniform(0.2, 1.5) * np.sin(np.outer(t, omegas) + rng.uniform(0, 6.3, 3)).sum(axis=1) / 3.0
    M += 0.05 * rng.standard_normal(t.size)  # a sampled moment jumps at every sample
    start = {"alpha_start": rng.uniform(-0.02, 0.02), "alpha_dot_start": rng.uniform(-0.3, 0.3)}
    return params, t, M, start


def test_agrees_with_the_fmu_through_fmpy_on_random_systems_of_every_variant(fmu_path):
    """Three random systems per variant, each with its own input and start; the FMU runs in a child process."""
    rng = np.random.default_rng(4)
    cases = [random_case(rng, variant) for variant in sorted(VARIANTS) for _ in range(3)]
    runs = [{"parameters": {**params, **start, "M_w0": 0.0}, "t_stop": t[-1], "step_size": STEP,
             "M_ext": (t[:-1], M[:-1]), "outputs": ("alpha",)} for params, t, M, start in cases]
    stuck = crossings = 0
    for (params, t, M, start), fmu in zip(cases, run_isolated(fmu_path, runs)):
        alpha = simulate_record(params, t, M, **start)
        assert np.max(np.abs(alpha - fmu["alpha"])) <= 1e-12, params
        stuck += np.count_nonzero(np.diff(alpha) == 0.0)  # steps spent stuck
        crossings += np.count_nonzero(np.diff(np.abs(alpha) > params["alpha_0"])) if params["alpha_0"] else 0
    assert stuck > 100 and crossings > 20  # the premise: the cases stick and cross the freeplay edges


def test_compiled_solver_computes_what_the_model_source_computes_in_python():
    """One source, two ways to run it: numba's result is the interpreter's, to the last bit."""
    params, t, M, start = random_case(np.random.default_rng(9), 4)
    expected = [0.0] * t.size
    model = exact.model(*(params[n] for n in ("J", "mu", "k", "alpha_0", "M_TK0", "M_TS0")))
    exact.run_held(model, (0.0, 1.0, 0.0, 0.0), start["alpha_start"], start["alpha_dot_start"], t.tolist(),
                   M.tolist(), expected)
    assert np.array_equal(simulate_record(params, t, M, **start), expected)


def test_a_resting_wheel_stays_where_it_is():
    """Variant 3 held by static friction: |M| < M_TS0 never breaks it away, alpha stays alpha_start exactly."""
    t = STEP * np.arange(500)
    M = 0.15 * np.sin(3.0 * t)
    params = {"alpha_0": 0.0, "M_TK0": 0.2, "M_TS0": 0.2}
    assert np.all(simulate_record(params, t, M, alpha_start=0.001) == 0.001)


@pytest.mark.parametrize("params, kwargs, error, match", [
    ({"J": 0.0}, {}, ParameterError, "J = 0.0 is not allowed"),
    ({"k": float("nan")}, {}, ParameterError, "k = nan is not allowed"),
    ({}, {"alpha_start": float("inf")}, ParameterError, "alpha_start = inf"),
    ({}, {"M": np.array([0.0, np.nan, 0.0])}, ValueError, "finite"),
])
def test_bad_values_are_refused_with_their_name(params, kwargs, error, match):
    t = np.array([0.0, 0.1, 0.2])
    M = kwargs.pop("M", np.zeros(3))
    with pytest.raises(error, match=match):
        simulate_record(params, t, M, **kwargs)


def test_chatter_beyond_the_solver_is_a_step_error():
    """A long sample step with tiny inertia: the rebound sequence of stops exceeds the solver's limit."""
    t = np.array([0.0, 1e3])
    with pytest.raises(StepError, match="stick-slip events"):
        simulate_record({"J": 1e-9, "mu": 0.0, "k": 1e3, "alpha_0": 0.0, "M_TK0": 1e-6, "M_TS0": 1e-6},
                        t, np.array([0.0, 0.0]), alpha_start=1.0)
