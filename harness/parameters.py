"""Parameters as users write them: FMU names or the paper's Table 1 names,
on the command line (``NAME=VALUE``) or in a TOML file.

Table 1 names (Alfa, Ampl, Omega, K, T_stat, T_kin, J, Tlum, Luz, Luz_gen, e)
map to the FMU's variables; ``np`` (noise power, rad^2/Hz) and ``sigma``
(noise standard deviation, rad) are the harness's own, since noise is added
to the record and does not act on the model.
"""

import tomllib

from ._validate import number
from .model.parameters import INPUTS, PARAMETERS

PAPER_NAMES = {v.paper_name: name for name, v in PARAMETERS.items() if v.paper_name}
NOISE_NAMES = ("np", "sigma")


def resolve(values):
    """Split ``{name: value}`` into (FMU start values, noise settings).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the allowed ones), a value
        that is not a number (a string such as "100" is refused: the command
        line's :func:`parse_assignments` reads its numbers), or a name given
        twice (once per naming).
    """
    fmu, noise = {}, {}
    for name, value in values.items():
        target = noise if name in NOISE_NAMES else fmu
        key = name if name in NOISE_NAMES else _fmu_name(name)
        if key in target:
            raise ValueError(f"parameter {key} is given twice (as {name} and by its other name)")
        target[key] = number(value, name)
    if "np" in noise and "sigma" in noise:
        raise ValueError("give the noise either as power np or as standard deviation sigma, not both")
    return fmu, noise


def _fmu_name(name):
    if name in PARAMETERS or name in INPUTS:
        return name
    if name in PAPER_NAMES:
        return PAPER_NAMES[name]
    raise ValueError(f"unknown parameter {name!r}; allowed: FMU names {', '.join([*PARAMETERS, *INPUTS])}, "
                     f"Table 1 names {', '.join(PAPER_NAMES)}, noise {', '.join(NOISE_NAMES)}")


def parse_assignments(items):
    """``["K=100", "Luz=0.01"]`` -> ``{"K": 100.0, "Luz": 0.01}``: the command line's numbers read (names
    checked by :func:`resolve`)."""
    values = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"expected NAME=VALUE, got {item!r}")
        try:
            values[name] = float(value)
        except ValueError:
            raise ValueError(f"{name} = {value.strip()!r} is not allowed: it must be a number "
                             f"(NAME=VALUE, e.g. K=100)") from None
    return values


def load_toml(path):
    """The ``[parameters]`` table of a TOML file (or its top level if it has none)."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise ValueError(f"cannot read parameter file {path}: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"parameter file {path} is not valid TOML: {e}") from None
    return data.get("parameters", data)
