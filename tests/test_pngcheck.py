"""The figure content check (tests/pngcheck.py) tells a plotted figure from an empty one."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest
from pngcheck import assert_plotted


def _figure(path: Path, curves: int) -> Path:
    fig, ax = plt.subplots(figsize=(6, 4))
    t = np.linspace(0.0, 1.0, 200)
    for k in range(curves):
        ax.plot(t, np.sin(2 * np.pi * (k + 1) * t), label=f"curve {k}")
    ax.set_xlabel("t [s]")
    ax.set_title("a figure")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def test_empty_axes_fail_and_plotted_curves_pass(tmp_path: Path) -> None:
    with pytest.raises(AssertionError, match="no data drawn"):
        assert_plotted(_figure(tmp_path / "empty.png", 0))
    assert_plotted(_figure(tmp_path / "two.png", 2), min_colours=2)
    with pytest.raises(AssertionError, match="colours"):
        assert_plotted(_figure(tmp_path / "one.png", 1), min_colours=2)
