"""phaseplane.plotting.studies: sweep heat maps say their units, keep their ticks apart, and name a constant reading."""

import numpy as np
import pyarrow as pa

from phaseplane.plotting.studies import MAX_TICKS, sweep_heatmap

LUZ = np.repeat(np.linspace(0.0, 0.02, 11), 11)
T_KIN = np.tile(np.linspace(0.0, 0.4, 11), 11)
TABLE = pa.table({"Luz": LUZ, "T_kin": T_KIN, "amplitude": 0.01 + LUZ * (1 - T_KIN), "thd": np.zeros(121)})


def test_axes_and_colour_bar_carry_units_and_few_ticks(tmp_path):
    fig = sweep_heatmap(TABLE, "amplitude", "Luz", "T_kin", ["Luz", "T_kin"], tmp_path / "a.png")
    fig.canvas.draw()
    ax, bar = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel(), bar.get_ylabel()) == ("Luz [rad]", "T_kin [N.m]", "amplitude [rad]")
    low, high = ax.get_xlim()
    labels = [t for t in ax.get_xticklabels() if t.get_text() and low <= t.get_position()[0] <= high]
    assert 2 <= len(labels) <= MAX_TICKS + 1
    boxes = sorted((t.get_window_extent() for t in labels), key=lambda b: b.x0)
    assert all(a.x1 < b.x0 for a, b in zip(boxes, boxes[1:]))  # no two tick labels overlap
    assert (tmp_path / "a.png").stat().st_size > 0


def test_a_reading_that_is_the_same_everywhere_is_written_not_coloured(tmp_path):
    fig = sweep_heatmap(TABLE, "thd", "Luz", "T_kin", ["Luz", "T_kin"], tmp_path / "t.png")
    assert len(fig.axes) == 1  # no colour bar
    assert [t.get_text() for t in fig.axes[0].texts] == ["thd = 0 everywhere"]
