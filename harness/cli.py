"""The ``phaseplane`` command: a thin layer over the harness functions.

Each subcommand lives in its own module, which provides
``register(subparsers)``: add its parser and set ``func(args) -> int``
(the exit code). A mistake of the user's (bad parameter, missing file,
malformed record) is reported in one line with exit code 2, never a
traceback.
"""

import argparse
import importlib
import sys
from pathlib import Path

from .driver import FmuError

DEFAULT_FMU = Path("dist") / "SteeringPendulum.fmu"

# Modules providing subcommands, in the order --help lists them.
COMMAND_MODULES = ("harness.commands", "harness.regress", "harness.sweep", "harness.freqresp", "harness.orbit",
                   "harness.identify")


class UsageError(ValueError):
    """A mistake in what the user asked for; reported in one line, exit code 2."""


def fmu_path(path):
    """The FMU to use: ``path`` if it exists; the default one is built if missing."""
    path = Path(path)
    if path.is_file():
        return path
    if path == DEFAULT_FMU:
        import build_fmu  # only when needed: it imports pythonfmu's builder
        print(f"phaseplane: {path} not found, building it", file=sys.stderr)
        return build_fmu.build(path.parent)
    raise UsageError(f"FMU not found: {path} (build it with: python build_fmu.py)")


def add_fmu_option(parser):
    """The ``--fmu`` option every simulating subcommand shares."""
    parser.add_argument("--fmu", default=str(DEFAULT_FMU),
                        help=f"the SteeringPendulum FMU (default {DEFAULT_FMU}, built if missing)")


def build_parser():
    parser = argparse.ArgumentParser(
        prog="phaseplane",
        description="Torsional vibrations of a motorcycle steering system in the phase plane "
                    "(Zardecki and Debowski 2017): simulate the SteeringPendulum FMU, analyse records.")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (UsageError, ValueError, FmuError, OSError) as e:
        print(f"phaseplane: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("phaseplane: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
