"""Simulate an unpacked FMU's default experiment with fmpy and plot its outputs (for documentation/).

``docplot.py STAGE PNG [MODEL_TOML]``: with the model's ``model.toml``, its ``[documentation_plot]``
(docspec.py) chooses the outputs and may add a second run of the default experiment with an input signal
(drawn dashed); fmugen writes the caption saying so into ``documentation/index.html``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
import numpy as np

# the build runs this script from the source tree, in whatever Python CMake found (pip's isolated build
# environment has fmpy and matplotlib, not frictionfmu): the package is imported from the tree beside it
sys.path.insert(1, str(Path(__file__).resolve().parents[1]))
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from docspec import PlotSpec
from fmpy import read_model_description, simulate_fmu
from fmugen import load
from frictionfmu.fmu import unit_of
from frictionfmu.inputs import piecewise_linear


def main(stage: str, png: str, spec_file: str | None = None) -> int:
    stage = str(Path(stage).resolve())
    md = read_model_description(stage)
    spec = load(Path(spec_file)).plot if spec_file else PlotSpec((), "", None)
    reals = [v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]
    by_name = {v.name: v for v in md.modelVariables}
    outs = [by_name[n] for n in spec.outputs] if spec.outputs else reals[:6]
    names = [v.name for v in outs]
    h = float(md.defaultExperiment.stepSize)
    runs = [("default experiment", simulate_fmu(stage, output=names, output_interval=h), "-")]
    if spec.input is not None:
        inp = spec.input
        signal = (piecewise_linear(inp.t, inp.values, name=inp.name, rate=inp.rate) if inp.rate else
                  np.array(list(zip(inp.t, inp.values, strict=True)), dtype=[("time", float), (inp.name, float)]))
        res = simulate_fmu(stage, output=[*names, inp.name], output_interval=h, input=signal)
        runs.append((f"with the input {inp.name}(t)", res, "--"))
        outs = [*outs, by_name[inp.name]]
    fig, axes = plt.subplots(len(outs), 1, sharex=True, figsize=(7, 1.6 * len(outs) + 0.8), squeeze=False)
    for ax, v in zip(axes[:, 0], outs, strict=True):
        for label, res, style in runs:
            if v.name in res.dtype.names:
                ax.plot(res["time"], res[v.name], style, lw=1.2, label=label)
        ax.set_ylabel(f"{v.name} [{unit_of(v) or '1'}]")
        ax.grid(alpha=0.3)
    if len(runs) > 1:
        axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{md.modelName}: default experiment (fmpy.simulate_fmu)")
    fig.tight_layout()
    Path(png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:4]))
