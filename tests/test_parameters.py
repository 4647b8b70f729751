"""parameters: the names users write (FMU or Table 1, noise), NAME=VALUE items and TOML files."""

import pytest

from phaseplane.parameters import load_toml, parse_assignments, resolve

# Table 1 of the paper against the FMU's variables (fmu_src/README.md's table), written out here.
TABLE_1 = {"Alfa": "alpha_start", "Ampl": "M_w0", "Omega": "omega", "K": "k", "T_stat": "M_TS0", "T_kin": "M_TK0",
           "J": "J", "Tlum": "mu", "Luz": "alpha_0", "Luz_gen": "luz_gen", "e": "epsilon"}


@pytest.mark.parametrize("paper, fmu", sorted(TABLE_1.items()))
def test_a_table_1_name_is_its_fmu_variable(paper, fmu):
    assert resolve({paper: 1.5}) == ({fmu: 1.5}, {})


def test_fmu_names_and_noise_settings_are_split():
    assert resolve({"k": 20.0, "M_ext": 0.5, "np": 1e-9}) == ({"k": 20.0, "M_ext": 0.5}, {"np": 1e-9})
    assert resolve({"sigma": 2e-4}) == ({}, {"sigma": 2e-4})


def test_an_unknown_name_is_refused_with_the_allowed_ones():
    with pytest.raises(ValueError, match=r"unknown parameter 'stiffness'.*Table 1 names.*\bK\b.*noise np, sigma"):
        resolve({"stiffness": 1.0})


def test_a_parameter_given_by_both_its_names_is_refused():
    with pytest.raises(ValueError, match="parameter k is given twice"):
        resolve({"K": 1.0, "k": 2.0})


def test_noise_as_power_and_as_sigma_at_once_is_refused():
    with pytest.raises(ValueError, match="either as power np or as standard deviation sigma"):
        resolve({"np": 1e-9, "sigma": 1e-4})


@pytest.mark.parametrize("value", ["soft", None, [1.0]])
def test_a_value_that_is_not_a_number_is_refused(value):
    with pytest.raises(ValueError, match="parameter K must be a number"):
        resolve({"K": value})


def test_assignments_are_split_at_the_first_equals_sign_and_stripped():
    assert parse_assignments([" K = 100", "Luz=1e-2", "name=a=b"]) == {"K": "100", "Luz": "1e-2", "name": "a=b"}
    assert parse_assignments([]) == {}


@pytest.mark.parametrize("item", ["K", "=1", ""])
def test_an_assignment_without_a_name_and_an_equals_sign_is_refused(item):
    with pytest.raises(ValueError, match="expected NAME=VALUE"):
        parse_assignments([item])


def test_a_toml_file_gives_its_parameters_table_or_else_its_top_level(tmp_path):
    (tmp_path / "table.toml").write_text('title = "x"\n[parameters]\nK = 20.0\nLuz = 0.01\n')
    (tmp_path / "top.toml").write_text("K = 20.0\nnp = 1e-9\n")
    assert load_toml(tmp_path / "table.toml") == {"K": 20.0, "Luz": 0.01}  # the title is not a parameter
    assert load_toml(tmp_path / "top.toml") == {"K": 20.0, "np": 1e-9}


def test_a_missing_or_malformed_toml_file_is_refused_with_its_name(tmp_path):
    with pytest.raises(ValueError, match=r"cannot read parameter file .*absent\.toml"):
        load_toml(tmp_path / "absent.toml")
    (tmp_path / "bad.toml").write_text("K = = 1\n")
    with pytest.raises(ValueError, match=r"parameter file .*bad\.toml is not valid TOML"):
        load_toml(tmp_path / "bad.toml")
