"""(c) The plant's own doStep cost (FrictionMass sliding, no events) against the trivial Integrator FMU.

Both are stepped from C (frictionfmu.native.step_only: doStep and nothing else), so the number is the
FMU's cost, not the importer's.
"""

from __future__ import annotations

from typing import Any

from common import BENCH_FMUS, ROOT, best_time
from frictionfmu.fmu import Slave
from frictionfmu.native import step_only

H = 1e-5


def _calibrate(slave: Slave, state: dict[str, float], window_s: float) -> int:
    """Steps per window of about ``window_s``."""
    n = 1000
    while True:
        per = best_time(lambda n=n: _go(slave, state, n), repeat=3)
        if per >= window_s or n >= 10_000_000:
            return n
        n = int(n * min(10.0, 1.2 * window_s / max(per, 1e-9)))


def _go(slave: Slave, state: dict[str, float], n: int) -> None:
    step_only(slave, state["t"], H, n)
    state["t"] = slave.time


def _per_step_pair(a: Slave, b: Slave, window_s: float = 1e-3, repeat: int = 200) -> tuple[float, int, float, int]:
    """Best time per doStep [s] of each of two FMUs over ``repeat`` windows of about ``window_s`` each, the
    windows of the two alternating (so a change of the machine's load or clock meets both), and the steps per
    window of each.

    Equal short windows for both FMUs: on a busy machine a long window is more likely to be preempted
    than a short one, which would bias the ratio.
    """
    sa, sb = {"t": a.time}, {"t": b.time}
    na, nb = _calibrate(a, sa, window_s), _calibrate(b, sb, window_s)
    ta, tb = float("inf"), float("inf")
    for _ in range(repeat):
        ta = min(ta, best_time(lambda: _go(a, sa, na), repeat=1))
        tb = min(tb, best_time(lambda: _go(b, sb, nb), repeat=1))
    return ta / na, na, tb / nb, nb


def run(fmi_version: int = 2, quick: bool = False) -> dict[str, Any]:
    repeat = 50 if quick else 200
    plant = Slave(ROOT / "build" / "fmus" / f"fmi{fmi_version}" / "FrictionMass.fmu", "plant")
    # sliding forward under u > fc from v0 > 0: accelerates towards (u - fc)/b, never reaches v = 0
    plant.setup(0.0, None, {"m": 7.58e-5, "b": 1e-4, "fc": 1.05e-2, "x0": 0.0, "v0": 1.0, "u": 0.02})
    plant.exit_init()
    floor = Slave(BENCH_FMUS / f"fmi{fmi_version}" / "Integrator.fmu", "integrator")
    floor.setup(0.0, None, {"u": 1.0})
    floor.exit_init()
    try:
        t_plant, n_plant, t_floor, n_floor = _per_step_pair(plant, floor, repeat=repeat)
        events = plant.get("events")
        py_step = best_time(lambda: floor.do_step(floor.time, H), repeat=5, number=2000)
    finally:
        plant.free()
        floor.free()
    if events != 0:
        raise RuntimeError(f"the FrictionMass benchmark run had {events:g} stick/slip events "
                           "(meant to have none)")
    return {"name": "c. plant doStep: FrictionMass vs Integrator floor",
            "plant_ns": t_plant * 1e9, "integrator_ns": t_floor * 1e9, "fmpy_dostep_ns": py_step * 1e9,
            "ratio": t_plant / t_floor, "target": 5.0, "lower_is_better": True,
            "detail": f"best of {repeat} alternating windows of ~1 ms ({n_plant} resp. {n_floor} doSteps of "
                      f"h = {H:g} s) from C, FMI {fmi_version}; one doStep through fmpy costs {py_step * 1e9:.0f} ns"}
