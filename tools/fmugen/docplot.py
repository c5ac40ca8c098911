"""Simulate an unpacked FMU's default experiment with fmpy and plot its Real outputs (for documentation/)."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from fmpy import read_model_description, simulate_fmu
from frictionfmu.fmu import unit_of


def main(stage: str, png: str) -> int:
    stage = str(Path(stage).resolve())
    md = read_model_description(stage)
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")][:6]
    res = simulate_fmu(stage, output=[v.name for v in outs], output_interval=float(md.defaultExperiment.stepSize))
    fig, axes = plt.subplots(len(outs), 1, sharex=True, figsize=(7, 1.6 * len(outs) + 0.8), squeeze=False)
    for ax, v in zip(axes[:, 0], outs, strict=True):
        ax.plot(res["time"], res[v.name], lw=1.2)
        ax.set_ylabel(f"{v.name} [{unit_of(v) or '1'}]")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{md.modelName}: default experiment (fmpy.simulate_fmu)")
    fig.tight_layout()
    Path(png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
