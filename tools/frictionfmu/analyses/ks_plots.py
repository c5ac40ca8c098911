"""Figures of the Kim & Singh (2005) studies (matplotlib, Agg backend, PNG files).

Each function draws one of the paper's figures from co-simulated results (recorded arrays of
:mod:`frictionfmu.analyses.ks_runs`) and, where there is one, the analytic reference of
:mod:`frictionfmu.analytic.kim_singh` beside it, and returns the path it wrote.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..plots import save_figure

__all__ = ["amplitude_sweep", "decoupled_states", "error_map", "input_profile", "moves", "response"]



def _save(fig: plt.Figure, path: Path) -> Path:
    return save_figure(fig, path, dpi=120)


def input_profile(path: Path, title: str, curves: Sequence[tuple[np.ndarray, np.ndarray, str]],
                  marks: Sequence[tuple[float, str]] = ()) -> Path:
    """Input force u(t) [N] held over each communication step (Figs. 3, 13, 14, 17).

    ``curves``: (time [s], u [N], label); ``marks``: vertical lines (time [s], label), e.g. Tf, tau.
    """
    fig, ax = plt.subplots(figsize=(7.0, 3.4))
    for t, u, label in curves:
        ax.step(t, u, where="post", lw=1.3, label=label)
    for tm, label in marks:
        ax.axvline(tm, color="0.5", ls=":", lw=1.0)
        ax.annotate(label, (tm, ax.get_ylim()[1]), textcoords="offset points", xytext=(2, -12), fontsize=8)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("u [N]")
    ax.set_title(title, fontsize=9)
    if len(curves) > 1:
        ax.legend(fontsize=8)
    return _save(fig, path)


def response(path: Path, title: str, res: np.ndarray, target: float, t_final: float | None = None,
             reference: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None) -> Path:
    """Positions and velocities of both masses (Figs. 4, 15, 16, 18): mass 1 solid, mass 2 dashed.

    ``reference``: (t, x1, v1, x2, v2) of the analytic closed form, drawn as dots.
    """
    t = res["time"]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.4))
    ax1.plot(t, res["plant.x1"], "C0-", lw=1.3, label="x1 (co-simulation)")
    ax1.plot(t, res["plant.x2"], "C1--", lw=1.3, label="x2 (co-simulation)")
    ax1.axhline(target, color="0.5", lw=0.8, ls=":")
    ax2.plot(t, res["plant.v1"], "C0-", lw=1.3, label="v1")
    ax2.plot(t, res["plant.v2"], "C1--", lw=1.3, label="v2")
    ax2.axhline(0.0, color="k", lw=0.5)
    if reference is not None:
        tr, x1, v1, x2, v2 = reference
        sl = slice(None, None, max(1, len(tr) // 60))
        ax1.plot(tr[sl], x1[sl], "k.", ms=3, label="closed form (Eq. 7, 11)")
        ax1.plot(tr[sl], x2[sl], "k.", ms=3)
        ax2.plot(tr[sl], v1[sl], "k.", ms=3)
        ax2.plot(tr[sl], v2[sl], "k.", ms=3)
    for ax in (ax1, ax2):
        if t_final is not None:
            ax.axvline(t_final, color="0.5", ls=":", lw=1.0)
        ax.legend(fontsize=8, loc="best")
    ax1.set_ylabel("position [m]")
    ax2.set_ylabel("velocity [m/s]")
    ax2.set_xlabel("time [s]")
    ax1.set_title(title, fontsize=9)
    return _save(fig, path)


def decoupled_states(path: Path, title: str, res: np.ndarray, t_final: float | None = None) -> Path:
    """Rigid mode theta and flexible mode q with their rates (Figs. 5, 19)."""
    t = res["time"]
    fig, axes = plt.subplots(2, 2, sharex=True, figsize=(8.0, 5.0))
    for ax, name, label in ((axes[0, 0], "theta", "theta [m]"), (axes[0, 1], "q", "q [m]"),
                            (axes[1, 0], "dtheta", "dtheta/dt [m/s]"), (axes[1, 1], "dq", "dq/dt [m/s]")):
        ax.plot(t, res[f"plant.{name}"], lw=1.3)
        ax.axhline(0.0, color="k", lw=0.5)
        if t_final is not None:
            ax.axvline(t_final, color="0.5", ls=":", lw=1.0)
        ax.set_ylabel(label)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def amplitude_sweep(path: Path, title: str, x: np.ndarray, A: np.ndarray, refused: np.ndarray, xlabel: str,
                    x_ref: np.ndarray | None = None, A_ref: np.ndarray | None = None,
                    spans: Sequence[tuple[float, float, str]] = (),
                    refusal_labels: Sequence[str] = ()) -> Path:
    """Pulse amplitudes A0..A3 [N] versus a swept quantity (Figs. 6, 7); refused designs as crosses.

    ``A``: shape (n, 4), NaN where refused; ``A_ref``: the analytic designs on ``x_ref``, drawn as lines;
    ``spans``: shaded intervals (lo, hi, label), e.g. the displacement bounds or the failure band;
    ``refusal_labels``: one text per refused point (e.g. its binding constraint), written beside its cross.
    """
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for j in range(4):
        if A_ref is not None and x_ref is not None:
            ax.plot(x_ref, A_ref[:, j], f"C{j}-", lw=1.0, alpha=0.7)
        ax.plot(x, A[:, j], f"C{j}o", ms=4, label=f"A{j} (co-simulation)")
    if refused.any():
        y0 = np.nanmin(A) if np.isfinite(A).any() else 0.0
        ax.plot(x[refused], np.full(int(refused.sum()), y0), "kx", ms=6, label="FMU refused the design")
        for xr, text in zip(x[refused], refusal_labels, strict=False):
            ax.annotate(text, (xr, y0), textcoords="offset points", xytext=(0, 6), rotation=90, fontsize=6,
                        ha="center", va="bottom")
    for lo, hi, label in spans:
        ax.axvspan(lo, hi, color="0.85", zorder=0)
        ax.annotate(label, (0.5 * (lo + hi), ax.get_ylim()[1]), textcoords="offset points", xytext=(0, -12),
                    ha="center", fontsize=8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("pulse amplitude [N]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=2, loc="best", framealpha=0.6)
    return _save(fig, path)


def error_map(path: Path, title: str, ek: np.ndarray, efc: np.ndarray, z: np.ndarray, label: str,
              log: bool = False) -> Path:
    """A map over the spring-constant and Coulomb-friction estimate errors [%] (Figs. 8, 9).

    ``z``: shape (len(ek), len(efc)); drawn as filled contours with labelled lines.
    """
    K, F = np.meshgrid(100.0 * ek, 100.0 * efc, indexing="ij")
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    zz = np.log10(np.maximum(z, 1e-300)) if log else z
    cs = ax.contourf(F, K, zz, levels=16, cmap="viridis")
    ln = ax.contour(F, K, zz, levels=8, colors="k", linewidths=0.5)
    ax.clabel(ln, fontsize=7, fmt="%.3g")
    fig.colorbar(cs, ax=ax, label=(f"log10 {label}" if log else label))
    ax.plot(F.ravel(), K.ravel(), "w.", ms=2)
    ax.set_xlabel("Coulomb friction estimate error (fc_model/fc - 1) [%]")
    ax.set_ylabel("spring constant estimate error (k_model/k - 1) [%]")
    ax.set_title(title, fontsize=9)
    return _save(fig, path)


def moves(path: Path, title: str, res: np.ndarray, target: float, move_errors: Sequence[float],
          tol: float) -> Path:
    """Successive application: positions and input over time, and |error| before each move (log scale)."""
    t = res["time"]
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.0))
    axes[0].plot(t, res["plant.x1"], "C0-", lw=1.2, label="x1")
    axes[0].plot(t, res["plant.x2"], "C1--", lw=1.0, label="x2")
    axes[0].axhline(target, color="0.5", ls=":", lw=0.8)
    axes[0].set_ylabel("position [m]")
    axes[0].legend(fontsize=8)
    axes[1].step(t, res["ctrl.u"], where="post", lw=1.0)
    axes[1].set_ylabel("u [N]")
    axes[1].set_xlabel("time [s]")
    n = np.arange(1, len(move_errors) + 1)
    axes[2].semilogy(n, np.abs(move_errors), "o-")
    axes[2].axhline(tol, color="C3", ls="--", lw=1.0, label=f"tol = {tol:g} m")
    axes[2].set_xlabel("move")
    axes[2].set_ylabel("|error| at the start of the move [m]")
    axes[2].legend(fontsize=8)
    axes[0].set_title(title, fontsize=9)
    return _save(fig, path)
