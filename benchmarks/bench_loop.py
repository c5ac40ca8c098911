"""(a) The native loop against the fmpy master, per coupled macro step of the Budai & Kovacs closed loop.

Both masters step FrictionMass + SampledPController (point A, tau = 2 ms, kp = 0.5 N m/rad, Table 1
plant) with communication step h = 0.1 ms, recording plant.x, plant.v and ctrl.u at every point. The
cost per step is the difference of two run lengths divided by the difference of their step counts, so
instantiation and initialisation cancel.
"""

from __future__ import annotations

from typing import Any

from common import best_time, budai_loop
from frictionfmu.master import Master
from frictionfmu.native import NativeMaster

H = 1e-4


def _fmpy_run(fmi_version: int, n: int) -> float:
    sc = budai_loop(fmi_version, step=H, stop=n * H)

    def once() -> float:
        m = Master(sc, fmi_version=fmi_version)
        try:
            return best_time(m.run, repeat=1)
        finally:
            m.close()

    return min(once() for _ in range(3))


def run(fmi_version: int = 2, quick: bool = False) -> dict[str, Any]:
    nf1, nf2 = (200, 1000) if quick else (500, 3000)
    nn1, nn2 = (1000, 21000) if quick else (1000, 101000)
    t_f1, t_f2 = _fmpy_run(fmi_version, nf1), _fmpy_run(fmi_version, nf2)
    fmpy_step = (t_f2 - t_f1) / (nf2 - nf1)
    nat = NativeMaster(budai_loop(fmi_version, step=H, stop=nn2 * H), fmi_version=fmi_version)
    try:
        t_n1 = best_time(lambda: nat.run(stop=nn1 * H), repeat=5)
        t_n2 = best_time(lambda: nat.run(stop=nn2 * H), repeat=5)
    finally:
        nat.close()
    native_step = (t_n2 - t_n1) / (nn2 - nn1)
    return {
        "name": "a. coupled macro step: native vs fmpy master",
        "fmpy_us_per_step": fmpy_step * 1e6,
        "native_us_per_step": native_step * 1e6,
        "ratio": fmpy_step / native_step,
        "target": 50.0,
        "detail": f"FrictionMass+SampledPController, point A, h = {H:g} s, 3 recorded variables, "
                  f"FMI {fmi_version}; steps {nf1}->{nf2} (fmpy), {nn1}->{nn2} (native)",
    }
