"""Kim & Singh (2005), "Controller Design for Flexible Systems With Friction: Pulse Amplitude Control":
the analytic side, one module per part of the paper.

- :mod:`.plant`: the floating oscillator (Eq. 1-8, Table 1, one plant class) and the three-pulse design data;
- :mod:`.three_pulse`: the three-pulse design (Sec. 3-4, Eq. 11-26);
- :mod:`.bounds`: the closed-form response (Eq. 7, 11) and the bounds of Sec. 5 (Eq. 27-41);
- :mod:`.maps`: Eq. 26 conditioning, the paper's iteration, the maps of Figs. 6-7;
- :mod:`.simulation`: exact event-driven simulation with stick/slip of any piecewise-constant input;
- :mod:`.stiction`: the stiction-aware profile of Sec. 7-8 (Eq. 44-71).

The names below are re-exported so that ``kim_singh.design_three_pulse`` etc. read as the paper does.
"""

from __future__ import annotations

from .bounds import (
    PulseBounds,
    Response,
    mass1_velocity_minimum,
    mass_ratio_bound,
    pulse_bounds,
    response,
    sinc_minimum,
)
from .maps import (
    DisplacementBounds,
    DisplacementMap,
    FrequencyMap,
    IterationFailureBand,
    displacement_bounds,
    displacement_map,
    eq26_condition,
    eq26_determinant,
    eq26_matrix,
    frequency_map,
    iteration_failure_band,
    paper_contraction,
    paper_iteration_map,
    singular_frequencies,
)
from .plant import FIG6_TIMES, MAIN_TIMES, TABLE1, DesignError, FloatingOscillator, PulseTimes, ThreePulseDesign
from .simulation import Mode, Phase, PiecewiseConstantInput, Trajectory, simulate
from .stiction import ProfileEvaluation, StictionDesign, design_stiction_profile, evaluate_profile, stiction_profile
from .three_pulse import (
    amplitudes_for_final_time,
    design_three_pulse,
    rigid_final_position,
    three_pulse_designs,
    zero_placement_matrix,
)

__all__ = [
    "FIG6_TIMES",
    "MAIN_TIMES",
    "TABLE1",
    "DesignError",
    "DisplacementBounds",
    "DisplacementMap",
    "FloatingOscillator",
    "FrequencyMap",
    "IterationFailureBand",
    "Mode",
    "Phase",
    "PiecewiseConstantInput",
    "ProfileEvaluation",
    "PulseBounds",
    "PulseTimes",
    "Response",
    "StictionDesign",
    "ThreePulseDesign",
    "Trajectory",
    "amplitudes_for_final_time",
    "design_stiction_profile",
    "design_three_pulse",
    "displacement_bounds",
    "displacement_map",
    "eq26_condition",
    "eq26_determinant",
    "eq26_matrix",
    "evaluate_profile",
    "frequency_map",
    "iteration_failure_band",
    "mass1_velocity_minimum",
    "mass_ratio_bound",
    "paper_contraction",
    "paper_iteration_map",
    "pulse_bounds",
    "response",
    "rigid_final_position",
    "simulate",
    "sinc_minimum",
    "singular_frequencies",
    "stiction_profile",
    "three_pulse_designs",
    "zero_placement_matrix",
]
