"""Parameters as users write them: names resolved, numbers refused when they are not numbers, TOML files."""

import pytest

from phaseplane.parameters import load_toml, parse_assignments, resolve

# Table 1 of the paper against the FMU's variables (fmu_src/README.md's table), written out here.
TABLE_1 = {"Alfa": "alpha_start", "Ampl": "M_w0", "Omega": "omega", "K": "k", "T_stat": "M_TS0", "T_kin": "M_TK0",
           "J": "J", "Tlum": "mu", "Luz": "alpha_0", "Luz_gen": "luz_gen", "e": "epsilon"}


@pytest.mark.parametrize("paper, fmu", sorted(TABLE_1.items()))
def test_each_table_1_name_is_its_fmu_variable(paper, fmu):
    assert resolve({paper: 1.5}) == ({fmu: 1.5}, {})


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


@pytest.mark.parametrize("item", ["=1", ""])
def test_an_assignment_without_a_name_is_refused(item):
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
