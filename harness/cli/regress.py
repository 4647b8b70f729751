"""The ``phaseplane regress`` subcommand: the FMU against reference results (FMI cross-check layout)."""

from . import add_fmu_option
from ..defaults import MAX_ERROR


def register(subparsers):
    """Add ``phaseplane regress``."""
    parser = subparsers.add_parser(
        "regress", help="compare the FMU with reference results (FMI cross-check layout)",
        description="Simulate every case of a reference directory and compare each signal with a "
                    "tolerance tube (fmpy.util.validate_signal) and a strict bound on the absolute error. "
                    "Exit code 0 when all pass, 1 when any fails, 2 on bad arguments.")
    add_fmu_option(parser)
    parser.add_argument("--reference", required=True, help="directory of reference cases")
    parser.add_argument("--max-error", type=float, default=MAX_ERROR,
                        help=f"largest allowed absolute error per sample (default {MAX_ERROR:g})")
    parser.add_argument("--regenerate", action="store_true",
                        help="write the reference cases into --reference instead of comparing")
    parser.set_defaults(func=_regress)


def _regress(args):
    """``phaseplane regress``: exit code 0 all pass, 1 any fails (2 is raised as a ValueError)."""
    from ..studies.regress import regenerate, regress

    if args.regenerate:
        for folder in regenerate(args.reference, args.fmu):
            print(folder)
        return 0
    results = regress(args.reference, args.fmu, args.max_error)
    print(format_table(results, args.max_error))
    return 0 if all(r.passed for r in results) else 1


def format_table(results, max_error):
    """The table ``phaseplane regress`` prints: one row per case and signal."""
    width = max(len("case"), *(len(r.case) for r in results))
    lines = [f"{'case':<{width}}  {'signal':<10} {'max |error|':>11}  {'outside tube':>12}  result",
             f"{'':-<{width}}  {'':-<10} {'':->11}  {'':->12}  ------"]
    for r in results:
        verdict = "pass" if r.passed else "FAIL" + (f": {r.message}" if r.message else "")
        lines.append(f"{r.case:<{width}}  {r.signal:<10} {r.max_error:>11.3g}  "
                     f"{f'{r.outside_tube}/{r.samples}':>12}  {verdict}")
    failed = sorted({f"{r.case}:{r.signal}" for r in results if not r.passed})
    lines.append(f"{len(results) - len(failed)}/{len(results)} signals pass (max |error| <= {max_error:g}, "
                 "inside the validate_signal tube)" + (f"; failed: {', '.join(failed)}" if failed else ""))
    return "\n".join(lines)
