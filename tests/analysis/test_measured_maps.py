"""analyze on measured records of the pendulum made independently of the project (measured_maps.py): no wrong
reading, the first harmonic as the clean record's. The full table: benchmarks/analyze_confusion.py."""

import functools

import pytest

from measured_maps import first_harmonic, record_set, wrong

from phaseplane.analysis.readings import analyze

# Two parameter sets in the four variants, each with its scenario's sensors, at most 40000 samples.
SEED, SYSTEMS, MAX_SAMPLES = 0, 2, 40_000


@functools.lru_cache(maxsize=None)
def records():
    return list(record_set(SEED, SYSTEMS, MAX_SAMPLES))


@pytest.mark.slow
@pytest.mark.parametrize("number", range(4 * SYSTEMS))
def test_no_wrong_reading_and_the_first_harmonic_of_the_motion(number):
    record, true, omega, periods = records()[number]
    readings = analyze(record.time, record.M, record.alpha)
    reading = readings["poincare"]["classification"]
    assert not wrong(true, reading), (record.name, record.artefacts, true, readings["poincare"]["reason"])
    clean = first_harmonic(record.clean_time, record.clean_alpha, omega, readings["t_transient"])
    assert readings["first_harmonic"]["amplitude"] == pytest.approx(clean, rel=0.02), record.name
    # the sensors' damage is reported
    if any("outlier" in artefact for artefact in record.artefacts):
        assert any("outlier" in warning for warning in readings["warnings"]), record.name
    if any("gap" in artefact for artefact in record.artefacts):
        assert readings["gaps"], record.name
