"""Parameters as users write them: names resolved, numbers refused when they are not numbers."""

import pytest

from phaseplane.parameters import parse_assignments, resolve


def test_table1_and_fmu_names_resolve_to_fmu_names_and_noise_apart():
    fmu, noise = resolve({"K": 100, "Luz": 0.01, "mu": 0.1, "np": 5e-10})
    assert fmu == {"k": 100, "alpha_0": 0.01, "mu": 0.1} and noise == {"np": 5e-10}


@pytest.mark.parametrize("value", ["100", True, None, [100]])
def test_a_value_that_is_not_a_number_is_refused_by_name(value):
    with pytest.raises(ValueError, match=r"^K = .* is not allowed: it must be a number"):
        resolve({"K": value})


def test_a_string_is_refused_as_one():
    with pytest.raises(ValueError, match="it must be a number, not a string"):
        resolve({"K": "100"})


def test_a_name_given_twice_or_unknown_is_refused():
    with pytest.raises(ValueError, match="given twice"):
        resolve({"K": 1.0, "k": 2.0})
    with pytest.raises(ValueError, match="unknown parameter 'Kx'.*allowed: FMU names"):
        resolve({"Kx": 1.0})
    with pytest.raises(ValueError, match="either as power np or as standard deviation sigma"):
        resolve({"np": 1e-10, "sigma": 1e-4})


def test_the_command_line_reads_its_numbers():
    assert parse_assignments(["K=100", " Luz = 0.01 "]) == {"K": 100.0, "Luz": 0.01}
    with pytest.raises(ValueError, match=r"^K = 'abc' is not allowed: it must be a number"):
        parse_assignments(["K=abc"])
    with pytest.raises(ValueError, match="expected NAME=VALUE"):
        parse_assignments(["K"])
