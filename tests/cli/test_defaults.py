"""Each ``phaseplane`` command's argparse defaults are its library function's signature defaults.

The pairs: ``analyze``/``analyze``, ``freqresp``/``frequency_response``,
``orbit``/``orbit_diagram``, ``sweep``/``sweep``, ``regress``/``regress``,
``shimmy``/``shimmy``, and the run settings of the studies (``RunSettings()``).
Where a command takes another form of a value (a range where the function
takes a list), the test compares what the command makes of its defaults.
The README states these differences.
"""

import dataclasses
import inspect

import numpy as np
import pytest

import phaseplane as pp
from phaseplane.cli import build_parser
from phaseplane.studies.settings import RunSettings


def _parse(*argv):
    return build_parser().parse_args(list(argv))


def _defaults(function):
    return {name: p.default for name, p in inspect.signature(function).parameters.items()
            if p.default is not inspect.Parameter.empty}


# command argv, library function, {option dest: parameter name}
PAIRS = [
    (["analyze", "r.csv"], pp.analyze, {"omega": "omega", "t_transient": "t_transient",
                                        "noise_sigma": "noise_sigma", "max_period": "max_period"}),
    (["freqresp", "--out", "d"], pp.frequency_response, {"amplitudes": "amplitudes", "fmu": "fmu",
                                                         "workers": "workers", "scheduler": "scheduler"}),
    (["orbit", "--out", "d"], pp.orbit_diagram, {"parameter": "name", "direction": "direction",
                                                 "strobe_phase": "strobe_phase", "fmu": "fmu", "workers": "workers",
                                                 "scheduler": "scheduler"}),
    (["sweep", "s.toml", "--out", "d"], pp.sweep, {"retry_failed": "retry_failed", "force": "force", "fmu": "fmu",
                                                   "workers": "workers", "scheduler": "scheduler"}),
    (["regress", "--reference", "r"], pp.regress, {"fmu": "fmu", "max_error": "max_error"}),
    (["diagnose", "r.csv"], pp.diagnose, {"seed": "seed", "workers": "workers", "time_limit": "time_limit",
                                             "held_input": "held"}),
    (["shimmy", "--out", "d"], pp.shimmy, {"variants": "variants", "amplitudes": "amplitudes",
                                           "readings_speeds": "readings_speeds", "pendulum_fmu": "pendulum_fmu",
                                           "tyre_fmu": "tyre_fmu", "workers": "workers",
                                           "scheduler": "scheduler"}),
]


@pytest.mark.parametrize("argv, function, options", PAIRS, ids=[pair[0][0] for pair in PAIRS])
def test_a_commands_defaults_are_its_functions(argv, function, options):
    args, defaults = _parse(*argv), _defaults(function)
    for dest, name in options.items():
        given = getattr(args, dest)
        expected = defaults[name]
        # a list on the command line, a tuple in a signature
        assert (list(given) if isinstance(given, (list, tuple)) else given) == \
               (list(expected) if isinstance(expected, (list, tuple)) else expected), (argv[0], dest)


@pytest.mark.parametrize("command", ["freqresp", "orbit"])
def test_the_study_commands_run_settings_are_run_settings_defaults(command):
    args = _parse(command, "--out", "d")
    default = RunSettings()
    for field in ("t_transient", "periods", "steps_per_period"):
        assert getattr(args, field) == getattr(default, field), (command, field)
    # the functions' settings=None means RunSettings()
    assert _defaults(pp.frequency_response)["settings"] is None and _defaults(pp.orbit_diagram)["settings"] is None


def test_freqresp_range_defaults_give_the_functions_default_frequencies():
    args = _parse("freqresp", "--out", "d")
    assert args.omega is None  # no list: the range
    expected = np.geomspace(args.omega_min, args.omega_max, args.n_omega)
    np.testing.assert_allclose(_defaults(pp.frequency_response)["omegas"], expected, rtol=1e-15)


def test_shimmy_settings_options_are_shimmy_settings_defaults():
    from phaseplane.studies.shimmy_settings import ShimmySettings

    args, default = _parse("shimmy", "--out", "d"), ShimmySettings()
    for field in ("step", "coupling", "t_stop"):
        assert getattr(args, field) == getattr(default, field), field


def test_the_run_settings_fields_are_all_checked_when_wrong():
    # every field of RunSettings refuses a value of the wrong kind in the one vocabulary
    for field, bad in (("t_transient", -1.0), ("periods", 2.5), ("steps_per_period", 8), ("max_period", 0),
                       ("seed", -1)):
        with pytest.raises(ValueError, match=rf"^run\.{field} = .* is not allowed: it must be "):
            RunSettings(**{field: bad})
    assert {f.name for f in dataclasses.fields(RunSettings)} == {"t_transient", "periods", "steps_per_period",
                                                                  "max_period", "seed"}
