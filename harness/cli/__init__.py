"""The ``phaseplane`` command: a thin layer over the package's functions.

Each subcommand lives in a module of this package that provides
``register(subparsers)``: it adds its parser and sets ``func(args) -> int``
(the exit code). Registering imports nothing heavy (``phaseplane --help``
stays quick); a command imports what it uses when it runs. Every error (a
mistake of the user's: bad argument or parameter, missing file, malformed
record, a request too large for memory; or a bug) is reported in one line on
stderr with exit code 2, never a traceback; Ctrl-C in one line with exit code 130.
"""

import argparse
import importlib
import sys

# Modules providing subcommands, in the order --help lists them.
COMMAND_MODULES = ("experiments", "regress", "studies", "shimmy", "identify", "diagnose", "build")


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (argparse prints the usage first)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def add_fmu_option(parser):
    """The ``--fmu`` option every simulating subcommand shares."""
    parser.add_argument("--fmu", metavar="FILE.fmu",
                        help="the SteeringPendulum FMU (default: the package's own, built on first use into "
                             "$PHASEPLANE_CACHE or ~/.cache/phaseplane)")


def add_model_options(parser):
    """``--params FILE.toml`` and ``--set NAME=VALUE``: the model's values, FMU or Table 1 names."""
    parser.add_argument("--params", metavar="FILE.toml", help="parameter values ([parameters] table or top level)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter value (FMU or Table 1 name; repeatable; overrides --params)")


def model_values(args):
    """``{name: value}`` from ``--params`` then ``--set`` (names checked where they are used)."""
    from ..parameters import load_toml, parse_assignments

    values = load_toml(args.params) if args.params else {}
    values.update(parse_assignments(args.set))
    return values


def add_dask_options(parser):
    """``--workers``, ``--scheduler`` and ``--no-progress``, shared by the commands that run on Dask."""
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the local Dask cluster (default: CPU count; 0: no Dask, "
                             "run serially in this process)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="use this running Dask scheduler instead of a local cluster")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def build_parser():
    """The argument parser of ``phaseplane`` with every subcommand."""
    from .. import __version__

    parser = _Parser(
        prog="phaseplane",
        description="Torsional vibrations of a motorcycle steering system in the phase plane "
                    "(Zardecki and Debowski 2017): simulate the SteeringPendulum FMU, analyse records.")
    parser.add_argument("--version", action="version", version=f"phaseplane {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


def main(argv=None):
    """Run ``phaseplane`` with ``argv`` (default: the process's arguments); return the exit code.

    Ctrl-C, wherever it comes (while the modules a command needs are still
    being imported, too), gives one line and exit code 130.
    """
    try:
        args = build_parser().parse_args(argv)
        return _run(args)
    except KeyboardInterrupt:
        print("phaseplane: interrupted", file=sys.stderr)
        return 130


def _run(args):
    """``args.func(args)``; its errors as one line on stderr and exit code 2."""
    from ..errors import FmuError

    try:
        return args.func(args)
    except (ValueError, FmuError, OSError) as e:
        return _fail(_first_line(e))
    except MemoryError:
        return _fail("out of memory: the request is larger than this machine can hold (fewer or shorter runs, "
                     "or fewer samples)")
    except Exception as e:  # a bug: still one line, with what it was
        return _fail(f"internal error, {type(e).__name__}: {_first_line(e)} (please report it with the command "
                     "that gave it)")


def _first_line(error):
    return (str(error).strip().splitlines() or [type(error).__name__])[0]


def _fail(message):
    print(f"phaseplane: error: {message}", file=sys.stderr)
    return 2
