"""phaseplane diagnose on records made the way a rig makes them, and on degenerate ones.

The records come from tests/measured_records.py (the pendulum driven by a
continuous moment, integrated by scipy, sampled, read through sensors), so
their truth is known without the project's simulator. A call is wrong when
it says present for an effect the system does not have, or absent for one
above the record's resolution; undecided is allowed, with its reason.
"""

import math

import numpy as np
import pytest

import measured_records as mr
from phaseplane import cli
from phaseplane.identification.diagnose import diagnose

# Systems unlike Table 1 (J, k, damping ratio, freeplay, friction as a share of the moment's amplitude) and
# their forcing (a share of omega_0, the sample time s, the seconds recorded): short, coarse records, cheap.
SYSTEMS = {
    "light stiff": ({"J": 0.15, "k": 200.0, "xi": 0.06, "alpha_0": 0.005, "friction": 0.2}, 0.6, 2e-3, 3.0),
    "heavy soft": ({"J": 0.9, "k": 40.0, "xi": 0.08, "alpha_0": 0.02, "friction": 0.3}, 0.8, 4e-3, 5.0),
}


def system(spec, variant):
    """(params, moment) of variant ``variant`` of a SYSTEMS entry; the moment swings the spring ~5 alpha_0."""
    values, ratio, _, _ = spec
    omega_0 = math.sqrt(values["k"] / values["J"])
    amplitude = values["k"] * 5.0 * values["alpha_0"] * abs(complex(1.0 - ratio ** 2, 2.0 * values["xi"] * ratio))
    friction = values["friction"] * amplitude
    params = {"J": values["J"], "mu": 2.0 * values["xi"] * math.sqrt(values["J"] * values["k"]), "k": values["k"],
              "alpha_0": values["alpha_0"], "M_TK0": friction, "M_TS0": 1.2 * friction}
    return mr.variant(params, variant), mr.sine(amplitude, ratio * omega_0)


def wrong(truth, call):
    """Whether ``call`` ("present", "absent", "undecided") on an effect of truth ``truth`` is wrong."""
    if call == "present":
        return not truth.present
    return call == "absent" and truth.present and truth.size >= 1.0


@pytest.mark.parametrize("name, variant, sensors", [
    ("light stiff", 1, [mr.white(0.01)]),
    ("light stiff", 3, [mr.white(0.01), mr.moment_noise(0.03)]),
    ("heavy soft", 2, [mr.ar1(0.01, 0.02)]),
    ("heavy soft", 4, [mr.encoder(12, 0.1)]),
])
def test_calls_on_measured_records_are_right_or_undecided_with_a_reason(name, variant, sensors):
    params, moment = system(SYSTEMS[name], variant)
    _, _, h, duration = SYSTEMS[name]
    record = mr.measure(mr.motion(params, moment, h, duration, t_start=0.3), sensors, seed=variant)
    report = diagnose(record.time, record.M, record.alpha)
    for effect in ("freeplay", "dry_friction"):
        found = report["evidence"][effect]
        assert found["call"] in ("present", "absent", "undecided")
        assert not wrong(record.truth[effect], found["call"]), (effect, record.truth[effect], found)
        if found["call"] == "undecided":
            assert found["reason"], found
        else:  # a call comes with a confidence that is a probability
            assert 0.0 <= report["confidence"][effect] <= 1.0


def test_present_needs_the_effect_above_the_records_resolution():
    """A freeplay of 2 % of the angle's amplitude on a slow, finely sampled record (omega_0 h = 0.01, so that
    no model error shows against the noise of 1 %): the statistics see it, the call does not claim it (a fifth
    of the resolution), and says why."""
    params = {"J": 1.0, "mu": 0.55, "k": 30.0, "alpha_0": 0.0008, "M_TK0": 0.0, "M_TS0": 0.0}
    omega = 0.5 * math.sqrt(30.0)
    moment = mr.sine(30.0 * 0.04 * abs(complex(1.0 - 0.25, 0.05)), omega)  # swings the spring to about 0.04 rad
    record = mr.measure(mr.motion(params, moment, 2e-3, 8.0, t_start=0.3), [mr.white(0.01)], seed=3)
    assert record.truth["freeplay"].size < 0.5  # the premise: well below the resolution
    found = diagnose(record.time, record.M, record.alpha)["evidence"]["freeplay"]
    assert found["likelihood_ratio"] > 25.0, found  # the premise: the statistical test alone would call it
    assert found["call"] == "undecided" and "below the record's resolution" in found["reason"], found


COLUMNS = ["--time-column", "t", "--input-column", "M", "--output-column", "alpha", "--no-progress"]


def _write(path, t, M, alpha):
    with open(path, "w") as f:
        f.write("t,M,alpha\n")
        f.writelines(f"{a!r},{b!r},{c!r}\n" for a, b, c in zip(map(float, t), map(float, M), map(float, alpha)))


def _clean(n=400, dt=5e-3):
    t = dt * np.arange(n)
    return t, np.sin(3.0 * t), 0.01 * np.sin(3.0 * t - 0.1)


@pytest.mark.parametrize("name, change, message", [
    ("3 rows", lambda t, M, a: (t[:3], M[:3], a[:3]), "needs at least"),
    ("times near 1e300", lambda t, M, a: (1e300 * (1.0 + 1e-6 * t), M, a), "are the times in seconds"),
    ("a step of 1e-300 s", lambda t, M, a: (1e-300 * np.arange(t.size), M, a), "are the times in seconds"),
    ("zero input, moving angle", lambda t, M, a: (t, 0.0 * M, 0.05 * np.exp(-0.5 * t) * np.cos(14.0 * t)),
     "moment M_w is constant"),
    ("mostly NaN", lambda t, M, a: (t, M, np.where(np.arange(t.size) % 3 == 0, a, np.nan)), "finite"),
])
def test_degenerate_records_give_one_line_and_exit_2(tmp_path, capsys, name, change, message):
    path = tmp_path / "record.csv"
    _write(path, *change(*_clean()))
    assert cli.main(["diagnose", str(path), *COLUMNS]) == 2, name
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("phaseplane: error: ") and message in err, err
    assert "internal error" not in err


def test_a_wheel_that_does_not_move_is_an_honest_reading(tmp_path, capsys):
    """alpha identically 0 under a moment: nothing to fit, both undecided with the reason, exit 0."""
    t, M, _ = _clean()
    path = tmp_path / "record.csv"
    _write(path, t, M, np.zeros(t.size))
    assert cli.main(["diagnose", str(path), *COLUMNS]) == 0
    out = capsys.readouterr().out
    assert out.startswith("freeplay: undecided: the wheel does not move") and "dry friction: undecided" in out


def test_an_outlier_of_1e308_and_nan_rows_are_left_out_and_named():
    """One angle sample of 1e308 and rows of NaN in a record of a linear system: left out, said so, and the
    record read as the linear system it is (no freeplay, no friction called present)."""
    params, moment = system(SYSTEMS["light stiff"], 1)
    record = mr.measure(mr.motion(params, moment, 2e-3, 3.0, t_start=0.3), [mr.white(0.01)], seed=4)
    alpha, M = record.alpha.copy(), record.M.copy()
    alpha[321] = 1e308
    M[[100, 700]] = np.nan
    report = diagnose(record.time, M, alpha)
    assert any("alpha: 1 outlier left out" in w for w in report["warnings"]), report["warnings"]
    assert any("M_w: 2 values not finite left out" in w for w in report["warnings"]), report["warnings"]
    assert report["freeplay"] is not True and report["dry_friction"] is not True, report["evidence"]


def test_fits_stopped_at_the_time_limit_decide_nothing_and_say_so():
    """A limit far below what the fits need: both undecided, "fits did not converge", soon after the limit."""
    params, moment = system(SYSTEMS["heavy soft"], 4)
    record = mr.measure(mr.motion(params, moment, 4e-3, 5.0, t_start=0.3), [mr.white(0.01)], seed=5)
    report = diagnose(record.time, record.M, record.alpha, workers=1, time_limit=0.3)
    assert report["freeplay"] is None and report["dry_friction"] is None
    for effect in ("freeplay", "dry_friction"):
        reason = report["evidence"][effect]["reason"]
        assert reason.startswith("fits did not converge") and "time limit (0.3 s)" in reason, reason
    assert report["wall_s"] < 10.0


def test_a_fit_the_solver_cannot_step_leaves_the_calls_undecided_with_why(monkeypatch):
    """The solver refusing a step (chatter) in one model's fit: no internal error, both undecided, the reason."""
    from phaseplane.identification import diagnose as diagnosis
    from phaseplane.model.model import StepError

    fit = diagnosis.identify_record

    def chattering(*args, fixed=None, **options):
        if fixed == diagnosis.MODELS["both"]:
            raise StepError("more than 1000 stick-slip events in the step")
        return fit(*args, fixed=fixed, **options)
    monkeypatch.setattr(diagnosis, "identify_record", chattering)
    params, moment = system(SYSTEMS["heavy soft"], 1)
    record = mr.measure(mr.motion(params, moment, 4e-3, 5.0, t_start=0.3), [mr.white(0.01)], seed=6)
    report = diagnose(record.time, record.M, record.alpha, workers=1)
    assert report["freeplay"] is None and report["dry_friction"] is None
    assert report["evidence"]["freeplay"]["reason"] == ("fits did not converge: the both model's fit failed (more "
                                                        "than 1000 stick-slip events in the step)")
