"""The optional parts of the install (pyproject's extras), and what to say when one is missing.

The core install runs the FMU, ``simulate``, ``analyze``, ``run``, ``paper``
and ``regress``; the studies on Dask need the ``studies`` extra, the
compiled solver of the identification the ``identification`` one (without it
the plain-Python solver runs, slower), libcosim the ``cosim`` one. An import
of a module that only an extra installs, made under :func:`extra_imports`,
fails with a :class:`~phaseplane.errors.MissingExtra` whose message names the extra and the pip
command; the command line prints it in one line (exit code 2).
"""

import contextlib

from .errors import MissingExtra

# The top-level modules the extras install -> the extra.
EXTRA_OF = {
    "dask": "studies",
    "distributed": "studies",
    "pyarrow": "studies",
    "numba": "identification",
    "llvmlite": "identification",
    "libcosimpy": "cosim",
}


def install_hint(extra):
    """The pip command that installs ``extra``."""
    return f"pip install 'phaseplane[{extra}]'"


@contextlib.contextmanager
def extra_imports():
    """Turn a ModuleNotFoundError for a module of an extra into a :class:`MissingExtra` naming the extra."""
    try:
        yield
    except ModuleNotFoundError as error:
        module = (error.name or "").partition(".")[0]
        if module not in EXTRA_OF:
            raise
        extra = EXTRA_OF[module]
        raise MissingExtra(f"{module} is not installed: it comes with phaseplane's {extra!r} extra "
                           f"({install_hint(extra)})", name=error.name) from None
