"""(b) The native loop against a hand-written event-driven scipy simulation of the same closed loop.

The engineer's version: restart ``solve_ivp`` at every sample with the new held ``u = -kp x(t_j)``,
a terminal event on ``v = 0`` (velocity reversal or sticking, decided by ``|u| <= fc``), a stuck mass
held until the next sample. Accuracy of both is the largest position error at the sampling instants
against the exact event-driven reference (frictionfmu.analytic.budai_kovacs.simulation).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from common import POINT_A, TABLE1, best_time, budai_loop
from frictionfmu.analytic.budai_kovacs import simulate_sampled_p_control
from frictionfmu.native import NativeMaster
from scipy.integrate import solve_ivp

#: solve_ivp settings tried: scipy's defaults, then tighter.
SETTINGS = (("RK45", 1e-3, 1e-6), ("DOP853", 1e-6, 1e-9), ("DOP853", 1e-10, 1e-13))
#: Position errors below ROUNDOFF * x0 count as round-off (both methods then have equal accuracy).
ROUNDOFF = 1e-13


def scipy_closed_loop(m: float, b: float, fc: float, kp: float, tau: float, x0: float, v0: float, n: int,
                      rtol: float, atol: float, method: str = "DOP853") -> np.ndarray:
    """Positions x(t_j), j = 0..n, of m x'' + b x' + fc sgn(x') = -kp x(t_j), integrated with solve_ivp."""
    xs = np.empty(n + 1)
    x, v = x0, v0
    for j in range(n + 1):
        xs[j] = x
        if j == n:
            break
        u = -kp * x
        t, t_end = j * tau, (j + 1) * tau
        while t < t_end:
            if v == 0.0:
                if abs(u) <= fc:
                    break  # stuck until the next sample
                s = math.copysign(1.0, u)
            else:
                s = math.copysign(1.0, v)

            def rhs(_t: float, y: np.ndarray, s: float = s, u: float = u) -> list[float]:
                return [y[1], (u - b * y[1] - fc * s) / m]

            def at_rest(_t: float, y: np.ndarray) -> float:
                return float(y[1])

            at_rest.terminal = True  # type: ignore[attr-defined]
            at_rest.direction = -s  # type: ignore[attr-defined]
            sol = solve_ivp(rhs, (t, t_end), [x, v], method=method, events=at_rest, rtol=rtol, atol=atol)
            if sol.status == 1:  # v = 0 inside the sample: reverse or stick, decided at the top
                t = float(sol.t_events[0][0])
                x, v = float(sol.y_events[0][0][0]), 0.0
                continue
            x, v = float(sol.y[0, -1]), float(sol.y[1, -1])
            break
    return xs


def run(fmi_version: int = 2, quick: bool = False) -> dict[str, Any]:
    tau, kp = POINT_A["tau"], POINT_A["kp"]
    n = 250 if quick else 1000  # 2 s at point A: 35 stick/slip events, stuck forever from t = 1.32 s
    p = TABLE1
    exact = simulate_sampled_p_control(p["m"], p["b"], p["fc"], kp, tau, p["x0"], p["v0"], n).x
    nat = NativeMaster(budai_loop(fmi_version, tau=tau, kp=kp, step=tau, stop=n * tau, record=["plant.x"]),
                       fmi_version=fmi_version)
    try:
        x_nat = nat.run()["plant.x"]
        t_nat = best_time(nat.run, repeat=7)  # reset + set-up + initialisation + loop, no instantiation
    finally:
        nat.close()
    err_nat = float(np.max(np.abs(x_nat - exact)))
    floor = ROUNDOFF * abs(p["x0"])  # errors below this are round-off: equal accuracy
    out: dict[str, Any] = {"name": "b. closed loop: native vs event-driven scipy solve_ivp",
                           "native_ms": t_nat * 1e3, "native_max_err": err_nat, "roundoff_floor": floor,
                           "target": 200.0, "scipy": []}
    for method, rtol, atol in SETTINGS:
        def go(mt: str = method, r: float = rtol, a: float = atol) -> np.ndarray:
            return scipy_closed_loop(p["m"], p["b"], p["fc"], kp, tau, p["x0"], p["v0"], n, r, a, mt)

        err = float(np.max(np.abs(go() - exact)))
        t_sp = best_time(go, repeat=2)
        out["scipy"].append({"method": method, "rtol": rtol, "atol": atol, "ms": t_sp * 1e3, "max_err": err,
                             "ratio": t_sp / t_nat, "native_as_accurate": err_nat <= max(err, floor)})
    # the ratio at equal or better accuracy: against the cheapest scipy setting that native is as accurate as
    ok = [sp for sp in out["scipy"] if sp["native_as_accurate"]]
    out["ratio"] = min(sp["ratio"] for sp in ok) if ok else float("nan")
    out["detail"] = (f"point A, {n} samples ({n * tau:g} s); max |x - x_exact| at the samples: native "
                     f"{err_nat:.2g} rad; scipy "
                     + ", ".join(f"{sp['method']} rtol {sp['rtol']:g}: {sp['max_err']:.2g} rad, "
                                 f"{sp['ratio']:.0f}x" for sp in out["scipy"])
                     + f" (equal accuracy: native error <= max(scipy error, {ROUNDOFF:g} x0))")
    return out
