"""Figures of the Budai & Kovács (2017) studies (matplotlib, Agg backend, PNG files).

:func:`point_figure` (Figs. 5 and 6: time histories with Coulomb friction and with effective viscous
damping, and their peak envelopes) and :func:`map_figure` (the co-simulated stability map over Fig. 4's
boundaries); the analytic charts (Figs. 1, 3, 4) are :mod:`frictionfmu.charts`'.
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
from ..charts import TAU_KP, boundaries, frame, table2_points
from ..plots import save_figure
from .bk_runs import LoopParameters

COULOMB, VISCOUS = "C0", "C2"  # blue and green, as in Figs. 5 and 6
DPI = 110  # every figure of the Budai & Kovacs studies


def _save(fig: plt.Figure, path: Path) -> Path:
    return save_figure(fig, path, dpi=DPI)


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
    boundaries(ax, replace(bk.fig4_boundaries(tau_ms, plant), describing_function=df), False, float(kps[-1]))
    dis = [r for r in rows if r.get("sim_verdict") in ("stable", "unstable") and r.get("eq24") != r["sim_verdict"]]
    if dis:
        ax.plot([r["tau"] * 1e3 for r in dis], [r["kp"] for r in dis], "x", color="k", ms=4, mew=0.8,
                label=f"Eq. 24 disagrees with the co-simulation ({len(dis)})")
    failed = [r for r in rows if r.get("error")]
    if failed:
        ax.plot([r["tau"] * 1e3 for r in failed], [r["kp"] for r in failed], "s", mfc="none", mec="m",
                label=f"failed runs ({len(failed)})")
    table2_points(ax)
    for colour, label in (("#9fd8a4", "co-simulation: stable"), ("#f2a6a0", "co-simulation: unstable"),
                          ("0.8", "co-simulation: undecided")):
        ax.plot([], [], "s", color=colour, label=label)
    frame(ax, taus[-1] * 1e3, kps[-1], TAU_KP,
           f"Stability map by co-simulation: {taus.size} x {kps.size} runs from rest at x0 = {lp.x0:g} rad")
    return _save(fig, path)
