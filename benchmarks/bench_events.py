"""(f) The event-exact loop (FMI 3 event mode: steps cut at every sampling instant) against today's fixed-step
loop, per recorded step of the Budai & Kovacs closed loop.

FrictionMass + SampledPController at point D (tau = 0.33 ms, kp = 0.6 N m/rad, Table 1 plant), recorded
every h = 1 ms, native C loop for both: FMI 3 lands on each t_j = j tau (about 3 event points per recorded
step, Event Mode at each) and is exact; FMI 2 steps h whole (the controller warns, samples once per step).
The cost per recorded step is the difference of two run lengths over the difference of their step counts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from common import best_time, budai_loop
from frictionfmu.fmu import model_info, uses_event_mode
from frictionfmu.native import NativeMaster

H, TAU, KP = 1e-3, 0.33e-3, 0.6


H_EXACT, EVERY = 1e-5, 100  # the fixed grid that contains every t_j and every recorded point: gcd(h, tau)


def _master(fmi_version: int, n2: int, step: float, build: Path | None) -> NativeMaster:
    return NativeMaster(budai_loop(fmi_version, tau=TAU, kp=KP, step=step, stop=n2 * H, build=build),
                        fmi_version=fmi_version)


def _per_step(nat: NativeMaster, n1: int, n2: int, every: int = 1, repeat: int = 5) -> float:
    """Seconds per recorded step (h = H apart): the difference of two run lengths over their step counts."""
    t1 = best_time(lambda: nat.run(stop=n1 * H, every=every), repeat=repeat)
    t2 = best_time(lambda: nat.run(stop=n2 * H, every=every), repeat=repeat)
    return (t2 - t1) / (n2 - n1)


def _has_event_mode(build: Path) -> bool:
    fmus = build / "fmus" / "fmi3"
    return all(uses_event_mode(model_info(fmus / f"{n}.fmu").md) for n in ("FrictionMass", "SampledPController"))


def run(fmi_version: int = 2, quick: bool = False, before: Path | None = None) -> dict[str, Any]:
    """``before``: an earlier build directory; its event-exact loop is measured too, alternately with ours
    (rounds of best-of-5), if its FMUs have FMI 3 event mode."""
    n1, n2 = (100, 1000) if quick else (200, 2000)
    rounds = 1 if quick else 3
    with_before = before is not None and _has_event_mode(before)
    fixed = _per_step(_master(2, n2, H, None), n1, n2)
    fixed_exact = _per_step(_master(2, n2, H_EXACT, None), n1, n2, every=EVERY)
    ours = _master(3, n2, H, None)
    theirs = _master(3, n2, H, before) if with_before else None
    exact, exact_before = float("inf"), float("inf")
    try:
        for _ in range(rounds):  # alternate, so both meet the same machine load
            exact = min(exact, _per_step(ours, n1, n2))
            if theirs is not None:
                exact_before = min(exact_before, _per_step(theirs, n1, n2))
    finally:
        ours.close()
        if theirs is not None:
            theirs.close()
    res: dict[str, Any] = {
        "name": "f. event-exact loop vs fixed-step loop",
        "event_us_per_recorded_step": exact * 1e6,
        "fixed_us_per_recorded_step": fixed * 1e6,
        "fixed_exact_us_per_recorded_step": fixed_exact * 1e6,
        "ratio": exact / fixed,
        "ratio_vs_exact_fixed": exact / fixed_exact,
        "detail": f"point D, tau = {TAU:g} s, recorded every h = {H:g} s, native loop; FMI 3 event mode (exact) "
                  f"vs FMI 2 fixed step h (inexact) and fixed step {H_EXACT:g} s recording every {EVERY}th point "
                  f"(exact: divides tau and h); recorded steps {n1}->{n2}"
                  + (f"; before: {before}" if with_before else
                     f"; before: {before} has no FMI 3 event mode, not measured" if before else ""),
    }
    if with_before:
        res["before_event_us_per_recorded_step"] = exact_before * 1e6
        res["ratio_vs_before"] = exact / exact_before
    return res
