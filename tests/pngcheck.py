"""Content checks for the PNG figures the tools write: pixel statistics, not file sizes.

A figure passes if its plotted data are there: enough *coloured* pixels (the data lines and markers; axes,
ticks and text are black or grey) spread over the image, in at least ``min_colours`` distinct hues (one per
plotted series or colour map band). An empty axes, a blank canvas or a figure with its curves missing fails.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import colors
from matplotlib import image as mpimg


def plot_stats(path: Path) -> tuple[float, int, float]:
    """(fraction of coloured pixels, number of hue bins (of 24) holding >= 0.02 % of the pixels, fraction of
    the image's 8 x 8 tiles that hold coloured pixels)."""
    img = mpimg.imread(str(path))[..., :3].astype(float)
    chroma = img.max(axis=2) - img.min(axis=2)
    coloured = chroma > 0.25
    frac = float(coloured.mean())
    hues = colors.rgb_to_hsv(np.clip(img[coloured], 0.0, 1.0))[:, 0] if coloured.any() else np.zeros(0)
    counts = np.histogram(hues, bins=24, range=(0.0, 1.0))[0]
    n_hues = int(np.sum(counts >= 2e-4 * coloured.size))
    h, w = coloured.shape
    tiles = [coloured[i * h // 8:(i + 1) * h // 8, j * w // 8:(j + 1) * w // 8].any()
             for i in range(8) for j in range(8)]
    return frac, n_hues, float(np.mean(tiles))


def assert_plotted(path: Path, min_colours: int = 1, min_fraction: float = 1e-3, min_spread: float = 0.15) -> None:
    """The figure at ``path`` shows plotted data (see the module docstring)."""
    frac, n_hues, spread = plot_stats(path)
    assert frac >= min_fraction, f"{path.name}: {frac:.2%} coloured pixels (< {min_fraction:.2%}): no data drawn"
    assert n_hues >= min_colours, f"{path.name}: {n_hues} colours of data (< {min_colours})"
    assert spread >= min_spread, f"{path.name}: data in {spread:.0%} of the image tiles (< {min_spread:.0%})"
