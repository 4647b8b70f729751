"""The numbers the documents quote are the constants of the code they describe.

Each entry finds every place a document quotes a limit (whitespace and line
breaks folded) and checks the number against the constant, so that a
constant changed without its documents fails here. The FMU's own
documentation (the modelDescription's index.html) is written from the
constants by the build (phaseplane.fmi.build).
"""

import math
import re
from pathlib import Path

import pytest

from phaseplane.defaults import RUN_PERIODS, RUN_SHOWN_PERIODS, RUN_STEPS_PER_PERIOD
from phaseplane.fmi.build import MODELS
from phaseplane.model.exact import MAX_EVENTS
from phaseplane.model.karnopp import MAX_STEPS
from phaseplane.model.model import BALANCE_TOLERANCE, MAX_RADIANS_PER_STEP
from phaseplane.model.parameters import DEFAULTS, PHASE_LIMIT
from phaseplane.studies.settings import MAX_RUN_STEPS, MAX_RUNS

ROOT = Path(__file__).resolve().parents[1]
README = "README.md"
FMU_README = "fmu_src/README.md"
# Table 1's fastest mode: max(omega, sqrt(k/J), mu/J), rad/s.
TABLE_1_RATE = max(DEFAULTS["omega"], math.sqrt(DEFAULTS["k"] / DEFAULTS["J"]), DEFAULTS["mu"] / DEFAULTS["J"])

# (document, pattern with one group per number, the numbers every match must give)
QUOTES = [
    (FMU_README, r"more than (\S+) rad of the fastest mode", [MAX_RADIANS_PER_STEP]),
    (FMU_README, r"the longest step, (\S+)/r s \((\S+) s for Table 1\)",
     [MAX_RADIANS_PER_STEP, round(MAX_RADIANS_PER_STEP / TABLE_1_RATE)]),
    (FMU_README, r"more than (\d+) events in one step", [MAX_EVENTS]),
    (FMU_README, r"more than (\d+) internal steps", [MAX_STEPS]),
    (FMU_README, r"beyond 2\^(\d+) = (\d+) rad its spacing exceeds 2\^-(\d+) rad",
     [math.log2(PHASE_LIMIT), PHASE_LIMIT, -math.log2(math.ulp(PHASE_LIMIT))]),
    (FMU_README, r"2\^(\d+)", [math.log2(PHASE_LIMIT)]),  # every power of two quoted is the phase limit
    (FMU_README, r"not closed to (\S+) of the energy scale", [BALANCE_TOLERANCE]),
    (README, r"would need more than its (\S+) internal steps", [MAX_STEPS]),
    (README, r"more than (\d+) runs needs `--force`", [MAX_RUNS]),
    (README, r"a run of more than 10\^(\d+) steps", [math.log10(MAX_RUN_STEPS)]),
    (README, r"sampled at T/(\d+) by default", [RUN_STEPS_PER_PERIOD]),
    (README, r"\) for (\d+) periods \(10 for a transient, 100 read\)", [RUN_PERIODS]),
    (README, r"\(the last (\d+) periods' time history", [RUN_SHOWN_PERIODS]),
]


def _text(document):
    return re.sub(r"\s+", " ", (ROOT / document).read_text())


@pytest.mark.parametrize("document, pattern, numbers", QUOTES, ids=[q[1] for q in QUOTES])
def test_every_quoted_limit_is_the_constant(document, pattern, numbers):
    matches = re.findall(pattern, _text(document))
    assert matches, f"{document} no longer says {pattern!r}: update this test with the document"
    for match in matches:
        quoted = [float(x) for x in (match if isinstance(match, tuple) else (match,))]
        assert quoted == [pytest.approx(n, rel=1e-12) for n in numbers], f"{document}: {pattern}"


def test_the_fmus_documentation_quotes_the_constants_it_is_written_from():
    about = re.sub(r"\s+", " ", MODELS["SteeringPendulum"].about)
    assert f"more than {MAX_RADIANS_PER_STEP:g} rad of the fastest mode" in about
    assert f"more than {MAX_EVENTS} events (exact solver) or {MAX_STEPS} internal steps" in about
    assert about.count(f"2^{round(math.log2(PHASE_LIMIT))}") == 2
    assert float(re.search(r"an energy balance not closed to (\S+)\.", about).group(1)) == BALANCE_TOLERANCE
