"""Analytic stability charts of the sampled P controller, Budai & Kovács (2017) Figs. 1, 3 and 4: the one
drawing of each (the ``bk_charts`` study and ``frictionfmu chart`` both draw through it; ``dpi`` is theirs).

Each chart is drawn from :mod:`frictionfmu.analytic.budai_kovacs` alone (no co-simulation):

- Fig. 1: dimensionless gain ``p`` against sampling time ``theta`` without friction: the stable region
  below ``min(Neimark-Sacker, flip)`` and the real-eigenvalue regions between the ``delta = 0`` curves;
- Fig. 3: the same with the Coulomb friction extension of Eq. 24 for a ``sigma/x0``;
- Fig. 4: ``kp`` [N m/rad] against ``tau`` [ms] for the Table 1 disk: the viscous limit, Eq. 24 with
  Coulomb friction, the describing-function limit, and the Table 2 points A-F.

:func:`boundaries`, :func:`table2_points` and :func:`frame` are the pieces the stability map of the
``bk_stability_map`` study draws over too.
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

YELLOW, GREEN, GRAY = "#f3dc6b", "#6fbf73", "0.55"
TAU_KP = ("sampling time tau [ms]", "proportional gain kp [N m/rad]")  # the axes of Fig. 4 and the maps
CLI_DPI = 100  # the charts of ``frictionfmu chart`` (the study's are its own)


def frame(ax: Any, x_max: float, y_max: float, labels: tuple[str, str], title: str) -> None:
    """The frame every chart shares: both axes from 0, their labels, a small title, the legend top right."""
    ax.set_xlim(0, x_max)
    ax.set_ylim(0, y_max)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper right")


def _fig1_regions(ax: Any, fb: bk.FrictionlessBoundary, p_top: float) -> None:
    """Fill the regions of Fig. 1 between their exact boundary curves (no grid: the red one is narrow)."""
    th, lim = fb.theta, fb.stable_limit
    top = np.minimum(lim, p_top)
    osc_hi = np.minimum(np.minimum(fb.real_high, lim), p_top)
    ax.fill_between(th, fb.real_low, osc_hi, color=YELLOW, lw=0)
    ax.fill_between(th, 0, np.minimum(fb.real_low, top), facecolor="none", edgecolor=GRAY, hatch="///", lw=0)
    alt = fb.real_high < lim
    ax.fill_between(th, np.minimum(fb.real_high, p_top), top, where=alt, facecolor="#f4b6b6", edgecolor="C3",
                    hatch="\\\\", lw=0.5)
    ax.plot(th, lim, "k-", lw=1.6)
    ax.plot(th, fb.real_low, "k:", lw=0.9)
    ax.plot(th, fb.real_high, "k:", lw=0.9)


def fig1(theta_max: float, p_max: float, n: int, path: Path, dpi: int) -> Path:
    """Fig. 1: frictionless stability chart with the eigenvalue sub-regions (dimensionless).

    Regions (between the exact curves of :func:`~frictionfmu.analytic.budai_kovacs.frictionless_stability_boundary`):
    complex multipliers inside the unit circle between ``p_low`` and ``min(p_high, p_limit)`` (yellow),
    real positive multipliers below ``p_low`` (gray hatching), real alternating multipliers between
    ``p_high`` and the flip limit where ``p_high`` is below the stability limit (red hatching; narrow,
    enlarged in the inset).
    """
    theta = np.linspace(theta_max / n, theta_max, n)
    fb = bk.frictionless_stability_boundary(theta)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    _fig1_regions(ax, fb, p_max)
    ax.plot([], [], "k-", lw=1.6, label="stability limit min(p_NS, p_flip)")
    ax.plot([], [], "k:", lw=0.9, label="delta = 0 (double real multiplier)")
    ax.plot([], [], "s", color=YELLOW, label="complex multipliers, |z| < 1 (oscillatory)")
    ax.plot([], [], "s", color="white", mec=GRAY, label="real, 0 < z < 1 (first order, gray hatching)")
    ax.plot([], [], "s", color="#f4b6b6", mec="C3", label="real, one in (-1, 0] (alternating, red hatching)")
    ts = bk.neimark_sacker_flip_crossover()
    ax.axvline(ts, color="0.4", lw=0.7, ls="--")
    ax.text(ts, 0.55 * p_max, f" theta* = {ts:.3f}\n (NS meets flip)", fontsize=7)
    frame(ax, theta_max, p_max, ("dimensionless sampling time theta = b tau / m", "dimensionless gain p = m kp / b^2"),
           "Fig. 1: stability chart neglecting dry friction")
    if theta_max > ts:
        ins = ax.inset_axes((0.62, 0.16, 0.35, 0.3))
        t2 = np.linspace(ts * 0.9, theta_max, n)
        fb2 = bk.frictionless_stability_boundary(t2)
        _fig1_regions(ins, fb2, p_max)
        lo = float(np.min(fb2.real_high[t2 >= ts]))
        hi = float(np.max(fb2.stable_limit[t2 >= ts * 0.9]))
        ins.set_xlim(t2[0], theta_max)
        ins.set_ylim(0.9 * lo, min(1.1 * hi, p_max))
        ins.tick_params(labelsize=6)
        ins.set_title("alternating region (zoom)", fontsize=6)
    return save_figure(fig, path, dpi)


def fig3(theta_max: float, p_max: float, sigma_over_x0: float, n: int, path: Path, dpi: int) -> Path:
    """Fig. 3: dimensionless chart with viscous damping and dry friction (Eq. 24 region hatched green)."""
    theta = np.linspace(theta_max / n, theta_max, n)
    f3 = bk.fig3_boundaries(theta, sigma_over_x0)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    lim = np.minimum(f3.frictionless, p_max)
    ax.fill_between(theta, 0, lim, color=YELLOW, label="stable without friction (Sec. 3.1)")
    ok = np.isfinite(f3.friction)
    up = np.minimum(np.where(ok, f3.friction, lim), p_max)
    ax.fill_between(theta, lim, up, where=ok, facecolor="none", edgecolor=GREEN, hatch="///",
                    label=f"extension by Coulomb friction, Eq. 24 (sigma/x0 = {sigma_over_x0:g})")
    ax.plot(theta, f3.frictionless, "k-", lw=1.4)
    ax.plot(theta, f3.friction, "-", color="darkgreen", lw=1.4)
    ax.plot(theta, f3.real_high, "k:", lw=0.8, label="delta = 0")
    frame(ax, theta_max, p_max, ("theta = b tau / m", "p = m kp / b^2"),
           "Fig. 3: dimensionless stability chart with viscous damping and dry friction")
    return save_figure(fig, path, dpi)


def boundaries(ax: Any, f4: bk.Fig4Boundaries, fill: bool, kp_max: float) -> None:
    tau_ms = f4.tau_ms
    free = np.minimum(f4.frictionless, kp_max)
    fric = np.minimum(np.where(np.isfinite(f4.friction), f4.friction, f4.frictionless), kp_max)
    df = np.minimum(f4.describing_function, kp_max)
    if fill:
        ax.fill_between(tau_ms, 0, free, color=YELLOW, label="stable without friction (Sec. 3.1)")
        ax.fill_between(tau_ms, free, np.maximum(fric, free), color=GREEN, alpha=0.8,
                        label="stable with Coulomb friction, Eq. 24 (Sec. 3.3)")
        ax.fill_between(tau_ms, 0, df, facecolor="none", edgecolor=GRAY, hatch="//",
                        label="stable by the describing function (Sec. 3.2)")
    ax.plot(tau_ms, f4.frictionless, "k-", lw=1.3, label=None if fill else "frictionless limit (Sec. 3.1)")
    ax.plot(tau_ms, f4.friction, "-", color="darkgreen", lw=1.6, label=None if fill else "Eq. 24")
    ax.plot(tau_ms, f4.describing_function, "--", color="0.3", lw=1.2,
            label=None if fill else "describing function (Sec. 3.2)")


def table2_points(ax: Any) -> None:
    for name, pt in bk.TABLE2_POINTS.items():
        ax.plot(pt.tau * 1e3, pt.kp, "ko", ms=4)
        ax.annotate(name, (pt.tau * 1e3, pt.kp), xytext=(4, 3), textcoords="offset points", fontsize=8)


def fig4(f4: bk.Fig4Boundaries, tau_max_ms: float, kp_max: float, path: Path, dpi: int) -> Path:
    """Fig. 4: stability chart of Table 1 in (tau, kp) (boundaries ``f4``), with the points of Table 2."""
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    boundaries(ax, f4, True, kp_max)
    table2_points(ax)
    frame(ax, tau_max_ms, kp_max, TAU_KP, "Fig. 4: stability chart with viscous damping and dry friction (Table 1)")
    return save_figure(fig, path, dpi)


def all_charts(out_dir: Path) -> list[Path]:
    """Figs. 1, 3 and 4 as ``out_dir/budai_kovacs_fig{1,3,4}.png`` (``frictionfmu chart``): theta up to 6, p up to
    10 (``sigma/x0 = 1``), tau from 0.05 to 5 ms and kp up to 1.2 N m/rad."""
    return [fig1(6.0, 10.0, 400, out_dir / "budai_kovacs_fig1.png", CLI_DPI),
            fig3(6.0, 10.0, 1.0, 300, out_dir / "budai_kovacs_fig3.png", CLI_DPI),
            fig4(bk.fig4_boundaries(np.linspace(0.05, 5.0, 120)), 5.0, 1.2, out_dir / "budai_kovacs_fig4.png",
                 CLI_DPI)]
