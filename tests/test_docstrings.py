"""Each function of the public API (phaseplane's lazy API) documents, numpy style, exactly its parameters.

The "Parameters" section lists names (``a, b : type`` documents two,
``**parameters`` the keyword arguments) in the signature's order; a class is
documented by its own docstring against the signature of its constructor
(the errors, whose constructors take their message, are left out).
"""

import inspect
import re

import pytest

import phaseplane


def documented(doc):
    """The names of the numpy-style "Parameters" section of ``doc``, in order (None: no such section)."""
    lines = inspect.cleandoc(doc or "").splitlines()
    starts = [i for i, line in enumerate(lines[:-1]) if line.strip() == "Parameters" and _rule(lines[i + 1])]
    if not starts:
        return None
    names = []
    section = lines[starts[0] + 2:]
    for i, line in enumerate(section):
        if i + 1 < len(section) and _rule(section[i + 1]):
            break  # the next section's title
        if line and not line[0].isspace():
            names += [name.strip().lstrip("*") for name in line.split(" : ")[0].split(",")]
    return names


def _rule(line):
    return re.fullmatch(r"-{3,}", line.strip()) is not None


def _signature_names(obj):
    parameters = inspect.signature(obj).parameters.values()
    return [p.name for p in parameters if p.name != "self"]


def _public_callables():
    """The API's functions and classes but its errors (whose constructor takes the message)."""
    for name in phaseplane.__all__:
        obj = getattr(phaseplane, name)
        if callable(obj) and not (isinstance(obj, type) and issubclass(obj, BaseException)):
            yield name, obj


@pytest.mark.parametrize("name, obj", list(_public_callables()), ids=lambda x: x if isinstance(x, str) else "")
def test_the_parameters_section_names_the_signatures_parameters_in_order(name, obj):
    names = documented(obj.__doc__)
    assert names is not None, f"phaseplane.{name} has no numpy-style Parameters section"
    assert names == _signature_names(obj), f"phaseplane.{name}: documented {names}, signature {_signature_names(obj)}"


def test_the_parser_reads_numpy_sections():
    doc = """Summary.

    Parameters
    ----------
    t, M : numpy.ndarray
        Times, s.
    omega : float, optional
        rad/s.
    **parameters
        FMU start values.

    Returns
    -------
    out : dict
    """
    assert documented(doc) == ["t", "M", "omega", "parameters"]
    assert documented("Summary only.") is None
