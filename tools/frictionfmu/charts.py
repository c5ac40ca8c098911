"""Analytic stability charts of the sampled P controller, Budai & Kovács (2017) Figs. 1, 3 and 4.

Each chart is drawn from :mod:`frictionfmu.analytic.budai_kovacs` alone (no co-simulation):

- Fig. 1: dimensionless gain ``p`` against sampling time ``theta`` without friction: the stable region
  below ``min(Neimark-Sacker, flip)`` and the real-eigenvalue band between the ``delta = 0`` curves;
- Fig. 3: the same with the Coulomb friction extension of Eq. 24 for ``sigma/x0 = 1``;
- Fig. 4: ``kp`` [N m/rad] against ``tau`` [ms] for the Table 1 disk: the viscous limit, Eq. 24 with
  Coulomb friction, the describing-function limit, and the Table 2 points A-F.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .analytic import budai_kovacs as bk
from .plots import save_figure

THETA_P = ("theta = b tau / m", "p = m kp / b^2")  # the axes of Figs. 1 and 3


def fig1(path: Path, n: int = 400) -> Path:
    """Frictionless chart (Fig. 1)."""
    theta = np.linspace(0.02, 6.0, n)
    b = bk.frictionless_stability_boundary(theta)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.fill_between(theta, 0, b.stable_limit, color="gold", alpha=0.45, label="stable (no friction)")
    ax.plot(theta, b.neimark_sacker, "k-", lw=1.0, label="Neimark-Sacker, |z| = 1")
    ax.plot(theta, b.flip, "k--", lw=1.0, label="flip, z = -1")
    ax.plot(theta, b.real_low, "b:", lw=1.0, label="delta = 0 (real multipliers)")
    ax.plot(theta, b.real_high, "b:", lw=1.0)
    return _finish(fig, ax, (theta[-1], 10.0), THETA_P, "Fig. 1: frictionless stability chart", path)


def fig3(path: Path, sigma_over_x0: float = 1.0, n: int = 300) -> Path:
    """Chart with the Coulomb friction extension of Eq. 24 (Fig. 3)."""
    theta = np.linspace(0.02, 6.0, n)
    b = bk.fig3_boundaries(theta, sigma_over_x0)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.fill_between(theta, 0, b.frictionless, color="gold", alpha=0.45, label="stable without friction")
    ok = np.isfinite(b.friction)
    ax.fill_between(theta[ok], b.frictionless[ok], np.maximum(b.friction[ok], b.frictionless[ok]),
                    facecolor="none", edgecolor="green", hatch="///", lw=0.0,
                    label=f"stabilised by friction (Eq. 24, sigma/x0 = {sigma_over_x0:g})")
    ax.plot(theta[ok], b.friction[ok], "g-", lw=1.2)
    ax.plot(theta, b.frictionless, "k-", lw=1.0)
    ax.plot(theta, b.real_low, "b:", lw=1.0, label="delta = 0")
    ax.plot(theta, b.real_high, "b:", lw=1.0)
    return _finish(fig, ax, (theta[-1], 10.0), THETA_P, "Fig. 3: Coulomb friction extends the stable region", path)


def fig4(path: Path, n: int = 120) -> Path:
    """Dimensional chart for the Table 1 disk with the Table 2 points (Fig. 4)."""
    tau_ms = np.linspace(0.05, 5.0, n)
    b = bk.fig4_boundaries(tau_ms)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.fill_between(tau_ms, 0, b.frictionless, color="gold", alpha=0.45, label="viscous b only (Sec. 3.1)")
    ok = np.isfinite(b.friction)
    ax.plot(tau_ms[ok], b.friction[ok], "g-", lw=1.4, label="Coulomb friction, Eq. 24 (x0 = 0.4 rad)")
    ax.plot(tau_ms, b.describing_function, color="0.35", ls="--", lw=1.2,
            label="describing function b_v + b_C (Sec. 3.2)")
    for name, pt in bk.TABLE2_POINTS.items():
        ax.plot(pt.tau * 1e3, pt.kp, "ko", ms=4)
        ax.annotate(name, (pt.tau * 1e3, pt.kp), textcoords="offset points", xytext=(4, 4), fontsize=8)
    return _finish(fig, ax, (tau_ms[-1], 1.2), ("tau [ms]", "kp [N m/rad]"),
                   "Fig. 4: stability limits of the disk (Table 1)", path)


def _finish(fig: plt.Figure, ax: Any, limits: tuple[float, float], labels: tuple[str, str], title: str,
            path: Path) -> Path:
    """The frame of every chart (both axes from 0 to ``limits``, labels, title, legend, grid), then save."""
    ax.set_xlim(0, limits[0])
    ax.set_ylim(0, limits[1])
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(f"Budai & Kovacs (2017) {title}", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, path, dpi=100)


def all_charts(out_dir: Path) -> list[Path]:
    """Figs. 1, 3 and 4 as ``out_dir/budai_kovacs_fig{1,3,4}.png``."""
    return [fig1(out_dir / "budai_kovacs_fig1.png"), fig3(out_dir / "budai_kovacs_fig3.png"),
            fig4(out_dir / "budai_kovacs_fig4.png")]
