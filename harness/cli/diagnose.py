"""The ``phaseplane diagnose`` subcommand: which of freeplay and dry friction a record shows."""

import json

from ..defaults import DIAGNOSE_TIME_LIMIT
from .identify import add_record_options, read_columns


def register(subparsers):
    """Add ``phaseplane diagnose`` to the command's subparsers."""
    parser = subparsers.add_parser(
        "diagnose", help="is there freeplay, is there dry friction (stick-slip), and how sure: from a record",
        description="Fit the four nested models (linear, freeplay, friction, both) to a record of moment and "
                    "angle and compare them by likelihood ratio; print whether freeplay and dry friction are "
                    "present, absent or undecided, with the evidence (estimates, likelihood ratios, the "
                    "Lissajous and Poincare features) and a confidence.")
    add_record_options(parser, "processes that fit the models side by side (default: one per model, at most "
                               "the CPU count)")
    parser.add_argument("--time-limit", type=float, default=DIAGNOSE_TIME_LIMIT, metavar="S",
                        help=f"seconds the fits may take; a model not fitted by then leaves the calls undecided "
                             f"(default {DIAGNOSE_TIME_LIMIT:g})")
    parser.set_defaults(func=_diagnose, workers=None)


def _diagnose(args):
    from ..identification.diagnose import diagnose

    t, M, alpha = read_columns(args)
    report = diagnose(t, M, alpha, seed=args.seed, workers=args.workers, progress=not args.no_progress,
                      time_limit=args.time_limit, held=args.held_input)
    print(json.dumps(report, indent=2) if args.json else _text(report), flush=True)
    if args.plot and report["evidence"]["models"]:
        from ..plotting.identify import diagnosis_plot

        diagnosis_plot(args.plot, *_fitted_stretch(t, M, alpha, report), report)
    return 0


def _fitted_stretch(t, M, alpha, report):
    """The finite rows of the record in the stretch the models were fitted to."""
    import numpy as np

    evidence = report["evidence"]
    t, M, alpha = (np.asarray(x, dtype=float) for x in (t, M, alpha))
    keep = np.isfinite(t) & np.isfinite(M) & np.isfinite(alpha)
    with np.errstate(invalid="ignore"):
        keep &= (t >= evidence["fitted_from"]) & (t <= evidence["fitted_until"])
    return t[keep], M[keep], alpha[keep]


def _text(report):
    """The two calls with their evidence in a few lines, then the models and the warnings."""
    evidence = report["evidence"]
    if not evidence["models"]:  # nothing fitted: the angle does not respond
        return "\n".join([f"{effect.replace('_', ' ')}: undecided: {evidence[effect]['reason']}"
                          for effect in ("freeplay", "dry_friction")] + [f"warning: {w}" for w in report["warnings"]])
    lines = []
    for effect, estimate, unit in (("freeplay", "alpha_0", "rad"), ("dry_friction", "M_TK0", "N.m")):
        found, confidence = evidence[effect], report["confidence"][effect]
        ci = found[f"{estimate}_ci95"]
        interval = "" if ci is None else f" [{ci[0]:.3g}, {ci[1]:.3g}]"
        sure = "" if confidence is None else f" (confidence {confidence:.3f})"
        lines.append(f"{effect.replace('_', ' ')}: {found['call']}{sure}: {found['reason']}; "
                     f"{estimate} = {found[estimate]:.3g}{interval} {unit} ({found['tested']})")
        lines.append(f"  {_feature(effect, found)}")
    lines.append(f"{'model':10s} {'chi2':>10s} {'BIC':>10s}   " + "  ".join(
        f"{name:>8s}" for name in ("J", "mu", "k", "alpha_0", "M_TK0", "M_TS0")))
    for name, model in evidence["models"].items():
        values = "  ".join(f"{model['estimates'][p]:8.4g}" for p in ("J", "mu", "k", "alpha_0", "M_TK0", "M_TS0"))
        lines.append(f"{name:10s} {model['chi2']:10.1f} {model['bic']:10.1f}   {values}")
    noise = evidence["noise"]
    lines.append(f"noise {noise['kind']} {noise['sigma']:.3g} rad ({evidence['effective_samples']:.0f} independent "
                 f"of {evidence['fitted_samples']} samples), best model {evidence['best_model']}, "
                 f"{report['wall_s']:.1f} s")
    lines += [f"warning: {w}" for w in report["warnings"]]
    return "\n".join(lines)


def _feature(effect, found):
    """The Lissajous feature of the finding in one line: the slope change across the dead zone, or the flat tops."""
    if effect == "freeplay":
        spring = found["restoring_moment"]
        slopes = [("-" if x is None else f"{x:.3g}") for x in (spring["slope_inside"], spring["slope_outside"])]
        return (f"restoring moment from the record: slope {slopes[0]} N.m/rad inside |alpha| < "
                f"{spring['band']:.3g} rad, {slopes[1]} N.m/rad outside")
    stick = found["stick_phases"]
    if not stick["phases"]:
        return "flat tops: the fitted model never sticks for long"
    sticks = (f"flat tops: the fitted model sticks {100 * stick['stuck_fraction']:.1f} % of the time (longest "
              f"{stick['longest_s']:.3g} s)")
    if stick["record_from_fit_sigmas"] is None:
        return sticks
    return (f"{sticks}; there the record is {stick['record_from_fit_sigmas']:.2f} noise deviations from it, "
            f"{stick['record_from_model_without_sigmas']:.2f} from the model without friction")
