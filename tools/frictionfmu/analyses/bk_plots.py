"""Figures of the Budai & Kovács (2017) studies (matplotlib, Agg backend, PNG files).

:func:`point_figure` (Figs. 5 and 6: time histories with Coulomb friction and with effective viscous
damping, and their peak envelopes), :func:`fig1`, :func:`fig3`, :func:`fig4` (the analytic stability
charts) and :func:`map_figure` (the co-simulated stability map over Fig. 4's boundaries).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from ..analytic import budai_kovacs as bk
from ..plots import save_figure
from .bk_runs import LoopParameters

COULOMB, VISCOUS = "C0", "C2"  # blue and green, as in Figs. 5 and 6
YELLOW, GREEN, GRAY = "#f3dc6b", "#6fbf73", "0.55"
TAU_KP = ("sampling time tau [ms]", "proportional gain kp [N m/rad]")  # the axes of Fig. 4 and the maps


def _save(fig: plt.Figure, path: Path) -> Path:
    return save_figure(fig, path, dpi=110)


def _frame(ax: Any, x_max: float, y_max: float, labels: tuple[str, str], title: str) -> None:
    """The frame every chart shares: both axes from 0, their labels, a small title, the legend top right."""
    ax.set_xlim(0, x_max)
    ax.set_ylim(0, y_max)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper right")


def point_figure(res: np.ndarray, point: str, loops: dict[str, tuple[str, str]],
                 params: dict[str, LoopParameters], envs: dict[str, bk.Envelope], path: Path) -> Path:
    """Time histories ``x(t)`` of both loops (top) and the amplitudes at the extrema (bottom).

    Parameters
    ----------
    res : result array with ``<plant>.x`` for each loop
    point : Table 2 label
    loops : ``{"coulomb": (plant, ctrl), "viscous": (plant, ctrl)}``
    params : the loops' parameters
    envs : the loops' envelopes (extrema)
    path : PNG file
    """
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8.0, 6.4), sharex=True, height_ratios=(3, 2))
    t = res["time"]
    lc = params["coulomb"]
    delta = lc.fc / lc.kp
    ax.axhspan(-delta, delta, color="0.9", label=f"sticking zone |x| <= fc/kp = {delta:.4g} rad")
    labels = {"coulomb": "Coulomb friction (Table 1 left)", "viscous": "effective viscous damping (Table 1 right)"}
    for model, colour in (("viscous", VISCOUS), ("coulomb", COULOMB)):
        plant, _ = loops[model]
        env = envs[model]
        ax.plot(t, res[f"{plant}.x"], color=colour, lw=0.9, label=labels[model])
        ax.plot(env.t, env.peaks, ".", color=colour, ms=3)
        bx.plot(env.t, env.amplitudes, ".-", color=colour, lw=0.8, ms=4,
                label=f"{model}: {env.shape()} envelope")
    ax.set_ylabel("x [rad]")
    ax.set_title(f"Budai & Kovacs (2017) point {point}: tau = {lc.tau * 1e3:g} ms, kp = {lc.kp:g} N m/rad "
                 "(co-simulation)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(True, alpha=0.3)
    bx.set_xlabel("t [s]")
    bx.set_ylabel("|x| at the extrema [rad]")
    bx.legend(fontsize=7)
    bx.grid(True, alpha=0.3)
    return _save(fig, path)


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


def fig1(theta_max: float, p_max: float, n: int, path: Path) -> Path:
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
    _frame(ax, theta_max, p_max, ("dimensionless sampling time theta = b tau / m", "dimensionless gain p = m kp / b^2"),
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
    return _save(fig, path)


def fig3(theta_max: float, p_max: float, sigma_over_x0: float, n: int, path: Path) -> Path:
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
    _frame(ax, theta_max, p_max, ("theta = b tau / m", "p = m kp / b^2"),
           "Fig. 3: dimensionless stability chart with viscous damping and dry friction")
    return _save(fig, path)


def _boundaries(ax: Any, f4: bk.Fig4Boundaries, fill: bool, kp_max: float) -> None:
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


def _points(ax: Any) -> None:
    for name, pt in bk.TABLE2_POINTS.items():
        ax.plot(pt.tau * 1e3, pt.kp, "ko", ms=4)
        ax.annotate(name, (pt.tau * 1e3, pt.kp), xytext=(4, 3), textcoords="offset points", fontsize=8)


def fig4(f4: bk.Fig4Boundaries, tau_max_ms: float, kp_max: float, path: Path) -> Path:
    """Fig. 4: stability chart of Table 1 in (tau, kp) (boundaries ``f4``), with the points of Table 2."""
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    _boundaries(ax, f4, True, kp_max)
    _points(ax)
    _frame(ax, tau_max_ms, kp_max, TAU_KP, "Fig. 4: stability chart with viscous damping and dry friction (Table 1)")
    return _save(fig, path)


def map_figure(rows: list[dict[str, Any]], taus: np.ndarray, kps: np.ndarray, lp: LoopParameters,
               path: Path, n_curve: int = 300) -> Path:
    """The co-simulated verdicts on the ``(tau, kp)`` grid over the boundaries of Fig. 4 (``n_curve`` points
    per boundary curve).

    Rows are in the order ``tau`` slowest, ``kp`` fastest (as the study builds them).
    """
    code = {"stable": 0.0, "undecided": 1.0, "unstable": 2.0}
    z = np.array([code.get(str(r.get("sim_verdict")), np.nan) for r in rows]).reshape(taus.size, kps.size).T
    fig, ax = plt.subplots(figsize=(7.2, 5.4))

    cmap = ListedColormap(["#9fd8a4", "0.8", "#f2a6a0"])
    ax.pcolormesh(taus * 1e3, kps, z, cmap=cmap, vmin=-0.5, vmax=2.5, shading="nearest")
    plant = bk.PlantParameters(m=lp.m, b=lp.b, fc=lp.fc, x0=lp.x0, v0=lp.v0)
    tau_ms = np.linspace(taus[0] * 1e3 * 0.5, taus[-1] * 1e3, n_curve)
    # the describing function at each gain's own velocity amplitude, as the map's verdicts take it
    df = bk.describing_function_gain_limit_from_rest(tau_ms * 1e-3, lp.m, lp.b, lp.fc, lp.x0)
    _boundaries(ax, replace(bk.fig4_boundaries(tau_ms, plant), describing_function=df), False, float(kps[-1]))
    dis = [r for r in rows if r.get("sim_verdict") in ("stable", "unstable") and r.get("eq24") != r["sim_verdict"]]
    if dis:
        ax.plot([r["tau"] * 1e3 for r in dis], [r["kp"] for r in dis], "x", color="k", ms=4, mew=0.8,
                label=f"Eq. 24 disagrees with the co-simulation ({len(dis)})")
    failed = [r for r in rows if r.get("error")]
    if failed:
        ax.plot([r["tau"] * 1e3 for r in failed], [r["kp"] for r in failed], "s", mfc="none", mec="m",
                label=f"failed runs ({len(failed)})")
    _points(ax)
    for colour, label in (("#9fd8a4", "co-simulation: stable"), ("#f2a6a0", "co-simulation: unstable"),
                          ("0.8", "co-simulation: undecided")):
        ax.plot([], [], "s", color=colour, label=label)
    _frame(ax, taus[-1] * 1e3, kps[-1], TAU_KP,
           f"Stability map by co-simulation: {taus.size} x {kps.size} runs from rest at x0 = {lp.x0:g} rad")
    return _save(fig, path)
