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


def _per_step(slave: Slave, window_s: float = 1e-3, repeat: int = 200) -> tuple[float, int]:
    """Best time per doStep [s] over ``repeat`` windows of about ``window_s`` each, and the steps per window.

    Equal short windows for both FMUs: on a busy machine a long window is more likely to be preempted
    than a short one, which would bias the ratio.
    """
    state = {"t": slave.time}

    def go(n: int) -> None:
        step_only(slave, state["t"], H, n)
        state["t"] = slave.time

    n = 1000
    while True:  # calibrate the window
        per = best_time(lambda n=n: go(n), repeat=3)
        if per >= window_s or n >= 10_000_000:
            break
        n = int(n * min(10.0, 1.2 * window_s / max(per, 1e-9)))
    return best_time(lambda: go(n), repeat=repeat) / n, n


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
        t_plant, n_plant = _per_step(plant, repeat=repeat)
        t_floor, n_floor = _per_step(floor, repeat=repeat)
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
            "detail": f"best of {repeat} windows of ~1 ms ({n_plant} resp. {n_floor} doSteps of h = {H:g} s) "
                      f"from C, FMI {fmi_version}; one doStep through fmpy costs {py_step * 1e9:.0f} ns"}
