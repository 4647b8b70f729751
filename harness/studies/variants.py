"""The paper's four variants of the model (section 5): Table 1 with some effects switched off.

1 linear (no freeplay, no dry friction), 2 freeplay only, 3 dry friction only,
4 both (Table 1 itself).
"""

from ..model.parameters import PARAMETERS
from ..simulation import model_parameters

# Per variant: its name and the FMU start values that differ from Table 1.
VARIANTS = {
    1: ("linear", {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}),
    2: ("freeplay only", {"M_TK0": 0.0, "M_TS0": 0.0}),
    3: ("dry friction only", {"alpha_0": 0.0}),
    4: ("freeplay and dry friction", {}),
}


def variant_parameters(variant, free=False):
    """Checked FMU start values of a variant; ``free``: generator off, start angle as for a free vibration."""
    return model_parameters(VARIANTS[variant][1], free=free)[0]


def variant_label(variant):
    """``"Variant 2, freeplay only (T_kin=0, T_stat=0)"``: the zeroed parameters by their Table 1 names."""
    zeroed = ", ".join(f"{PARAMETERS[name].paper_name}=0" for name in VARIANTS[variant][1]) or "Table 1"
    return f"Variant {variant}, {VARIANTS[variant][0]} ({zeroed})"
