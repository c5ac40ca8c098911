"""(e) The event-exact loop (FMI 3 event mode: steps cut at every sampling instant) against today's fixed-step
loop, per recorded step of the Budai & Kovacs closed loop.

FrictionMass + SampledPController at point D (tau = 0.33 ms, kp = 0.6 N m/rad, Table 1 plant), recorded
every h = 1 ms, native C loop for both: FMI 3 lands on each t_j = j tau (about 3 event points per recorded
step, Event Mode at each) and is exact; FMI 2 steps h whole (the controller warns, samples once per step).
The cost per recorded step is the difference of two run lengths over the difference of their step counts.
"""

from __future__ import annotations

from typing import Any

from common import best_time, budai_loop
from frictionfmu.native import NativeMaster

H, TAU, KP = 1e-3, 0.33e-3, 0.6


H_EXACT, EVERY = 1e-5, 100  # the fixed grid that contains every t_j and every recorded point: gcd(h, tau)


def _per_step(fmi_version: int, n1: int, n2: int, step: float = H, every: int = 1) -> float:
    """Seconds per recorded step (h = H apart) of the loop at communication step ``step``."""
    sc = budai_loop(fmi_version, tau=TAU, kp=KP, step=step, stop=n2 * H)
    nat = NativeMaster(sc, fmi_version=fmi_version)
    try:
        t1 = best_time(lambda: nat.run(stop=n1 * H, every=every), repeat=5)
        t2 = best_time(lambda: nat.run(stop=n2 * H, every=every), repeat=5)
    finally:
        nat.close()
    return (t2 - t1) / (n2 - n1)


def run(fmi_version: int = 2, quick: bool = False) -> dict[str, Any]:
    n1, n2 = (100, 1000) if quick else (200, 2000)
    fixed = _per_step(2, n1, n2)
    fixed_exact = _per_step(2, n1, n2, step=H_EXACT, every=EVERY)
    exact = _per_step(3, n1, n2)
    return {
        "name": "e. event-exact loop vs fixed-step loop",
        "event_us_per_recorded_step": exact * 1e6,
        "fixed_us_per_recorded_step": fixed * 1e6,
        "fixed_exact_us_per_recorded_step": fixed_exact * 1e6,
        "ratio": exact / fixed,
        "ratio_vs_exact_fixed": exact / fixed_exact,
        "detail": f"point D, tau = {TAU:g} s, recorded every h = {H:g} s, native loop; FMI 3 event mode (exact) "
                  f"vs FMI 2 fixed step h (inexact) and fixed step {H_EXACT:g} s recording every {EVERY}th point "
                  f"(exact: divides tau and h); recorded steps {n1}->{n2}",
    }
