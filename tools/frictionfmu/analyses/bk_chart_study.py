"""Budai & Kovacs (2017) ``bk_charts``: Figs. 1, 3 and 4 from the analytic module, the Table 2 points on Fig. 4."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..analytic import budai_kovacs as bk
from ..charts import fig1, fig3, fig4
from ..checks import CheckResult
from ..scenario import Scenario
from ..tables import write_rows
from . import AnalysisContext, AnalysisResult, register
from .bk_plots import DPI
from .options import Options, Spec, at_least, positive


def boundary_crossing(tau_lo: float, tau_hi: float) -> tuple[float, float]:
    """``(tau, kp)`` where the Eq. 24 and describing-function limits of Fig. 4 cross (s, N m/rad)."""

    def diff(tau: float) -> float:
        f = bk.fig4_boundaries(np.array([tau * 1e3]))
        return float(f.friction[0] - f.describing_function[0])

    tau = float(brentq(diff, tau_lo, tau_hi, xtol=1e-12))
    return tau, float(bk.fig4_boundaries(np.array([tau * 1e3])).friction[0])


OPTIONS: Spec = {"theta_max": positive(float, 5.0), "p_max": positive(float, 5.0),
                 "sigma_over_x0": positive(float, 1.0), "tau_max_ms": positive(float, 5.0),
                 "kp_max": positive(float, 1.0), "n": at_least(10, 400)}


@register("bk_charts", OPTIONS)
def bk_charts(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Figs. 1, 3 and 4 (analytic), with the Table 2 points placed on Fig. 4.

    Options: ``theta_max``, ``p_max`` (axes of Figs. 1 and 3), ``sigma_over_x0`` (Fig. 3, default 1),
    ``tau_max_ms``, ``kp_max`` (axes of Fig. 4, ms and N m/rad), ``n`` (samples per curve).
    """

    o = Options(sc, OPTIONS)
    theta_max, p_max, s_x0 = o["theta_max"], o["p_max"], o["sigma_over_x0"]
    tau_max_ms, kp_max, n = o["tau_max_ms"], o["kp_max"], o["n"]
    if ctx.quick:
        n = min(n, 60)
    out = AnalysisResult()
    d = ctx.out_dir
    tau_ms = np.linspace(tau_max_ms / n, tau_max_ms, n)
    f4 = bk.fig4_boundaries(tau_ms)
    out.plots += [fig1(theta_max, p_max, n, d / "fig1_frictionless.png", DPI),
                  fig3(theta_max, p_max, s_x0, n, d / "fig3_dimensionless.png", DPI),
                  fig4(f4, tau_max_ms, kp_max, d / "fig4_stability_chart.png", DPI)]
    rows = [{"tau_ms": float(t), "kp_frictionless": float(a), "kp_eq24": float(b), "kp_describing_function": float(c)}
            for t, a, b, c in zip(f4.tau_ms, f4.frictionless, f4.friction, f4.describing_function, strict=True)]
    out.tables += write_rows(rows, list(rows[0]), d / "fig4_boundaries.csv")[:1]
    # where the paper places the points (Sec. 4): A near the crossing of Eq. 24 and DF, D on the
    # frictionless boundary, and each point's side of the Eq. 24 / DF boundaries
    tau_x, kp_x = boundary_crossing(1e-3, 3e-3)
    a = bk.TABLE2_POINTS["A"]
    dist = math.hypot((a.tau - tau_x) / tau_max_ms * 1e3, (a.kp - kp_x) / kp_max)
    out.checks.append(CheckResult(
        "Fig. 4: point A lies near the crossing of the Eq. 24 and describing-function boundaries", "bk_charts",
        f"crossing at tau = {tau_x * 1e3:.4f} ms, kp = {kp_x:.4f} N m/rad", dist,
        "distance in axis fractions <= 0.05", dist <= 0.05))
    d_pt = bk.TABLE2_POINTS["D"]
    kp_free = float(bk.frictionless_gain_limit(d_pt.tau, bk.TABLE1.m, bk.TABLE1.b))
    out.checks.append(CheckResult(
        "Fig. 4: point D lies on the frictionless stability boundary", "bk_charts",
        f"kp_limit(0.33 ms) = {kp_free:.4f} N m/rad", d_pt.kp / kp_free - 1.0, "|kp_D / kp_limit - 1| <= 0.02",
        abs(d_pt.kp / kp_free - 1.0) <= 0.02))
    paper_c = {"A": True, "B": False, "C": True, "D": True, "E": True, "F": True}
    paper_v = {"A": True, "B": True, "C": False, "D": True, "E": True, "F": True}
    P, E = bk.TABLE1, bk.TABLE1_EFFECTIVE
    for name, pt in bk.TABLE2_POINTS.items():
        theta = float(bk.dimensionless_time(pt.tau, P.b, P.m))
        p = float(bk.dimensionless_gain(pt.kp, P.b, P.m))
        sigma = float(bk.dimensionless_friction(P.fc, P.b, P.m))
        c = bk.is_stable_with_friction(p, theta, sigma / P.x0)
        v = bool(bk.is_stable_describing_function(pt.tau, pt.kp, E.m, E.b_v, E.b_c))
        out.checks.append(CheckResult(
            f"Fig. 4: point {name} on the side of the Eq. 24 and DF boundaries that Sec. 4 reports", "bk_charts",
            f"Eq. 24 {'stable' if paper_c[name] else 'unstable'}, DF {'stable' if paper_v[name] else 'unstable'}",
            float(bk.spectral_radius(p, theta)), f"got Eq. 24 {'stable' if c else 'unstable'}, "
                                                 f"DF {'stable' if v else 'unstable'}; got = max |z| without friction",
            c == paper_c[name] and v == paper_v[name]))
    out.notes.append(f"Eq. 24 and describing-function boundaries cross at tau = {tau_x * 1e3:.6f} ms, "
                     f"kp = {kp_x:.6f} N m/rad (point A: 2 ms, 0.5 N m/rad)")
    return out
