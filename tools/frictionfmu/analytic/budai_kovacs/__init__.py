"""Budai & Kovacs (2017), "On the Stability of Digital Position Control with Viscous Damping and Coulomb
Friction": the analytic side, one module per section of the paper.

- :mod:`.parameters`
- :mod:`.sampled_map`
- :mod:`.frictionless`
- :mod:`.coulomb`
- :mod:`.describing_function`
- :mod:`.charts`
- :mod:`.simulation`: the exact event-driven reference simulator of the sampled loop;
- :mod:`.classify`: envelope analysis and the stability verdict of a simulated run

The public names are re-exported here (``budai_kovacs.critical_gain`` etc.).
"""

from __future__ import annotations

from .charts import (
    Fig3Boundaries,
    Fig4Boundaries,
    describing_function_gain_limit,
    describing_function_gain_limit_from_rest,
    describing_function_velocity,
    fig3_boundaries,
    fig4_boundaries,
    friction_gain_limit,
    frictionless_gain_limit,
    is_stable_describing_function,
    is_stable_describing_function_from_rest,
)
from .classify import Envelope, StabilityVerdict, Verdict, classify_run, envelope
from .coulomb import (
    critical_amplitude,
    critical_gain,
    critical_gain_curve,
    effective_oscillator,
    is_stable_with_friction,
)
from .describing_function import coulomb_effective_damping
from .frictionless import (
    EigenvalueRegime,
    FrictionlessBoundary,
    characteristic_coefficients,
    characteristic_multipliers,
    discriminant,
    eigenvalue_regime,
    flip_gain,
    frictionless_stability_boundary,
    is_stable_frictionless,
    neimark_sacker_flip_crossover,
    neimark_sacker_gain,
    real_eigenvalue_gains,
    spectral_radius,
)
from .parameters import (
    TABLE1,
    TABLE1_EFFECTIVE,
    TABLE2_POINTS,
    ControlPoint,
    EffectiveViscousParameters,
    PlantParameters,
    dimensionless_friction,
    dimensionless_gain,
    dimensionless_time,
    friction_magnitude,
    proportional_gain,
    sampling_time,
)
from .sampled_map import decay_double_integral, decay_integral, epsilon, friction_vector, sampled_map, transition_matrix
from .simulation import (
    EventKind,
    EventLog,
    Mode,
    RestAt,
    SampledRun,
    departure_kind,
    rest_in_step,
    simulate_effective_viscous,
    simulate_sampled_p_control,
    slide_propagate,
    time_to_rest,
)

__all__ = [
    "TABLE1",
    "TABLE1_EFFECTIVE",
    "TABLE2_POINTS",
    "ControlPoint",
    "EffectiveViscousParameters",
    "EigenvalueRegime",
    "Envelope",
    "EventKind",
    "EventLog",
    "Fig3Boundaries",
    "Fig4Boundaries",
    "FrictionlessBoundary",
    "Mode",
    "PlantParameters",
    "RestAt",
    "SampledRun",
    "StabilityVerdict",
    "Verdict",
    "characteristic_coefficients",
    "characteristic_multipliers",
    "classify_run",
    "coulomb_effective_damping",
    "critical_amplitude",
    "critical_gain",
    "critical_gain_curve",
    "decay_double_integral",
    "decay_integral",
    "departure_kind",
    "describing_function_gain_limit",
    "describing_function_gain_limit_from_rest",
    "describing_function_velocity",
    "dimensionless_friction",
    "dimensionless_gain",
    "dimensionless_time",
    "discriminant",
    "effective_oscillator",
    "eigenvalue_regime",
    "envelope",
    "epsilon",
    "fig3_boundaries",
    "fig4_boundaries",
    "flip_gain",
    "friction_gain_limit",
    "friction_magnitude",
    "friction_vector",
    "frictionless_gain_limit",
    "frictionless_stability_boundary",
    "is_stable_describing_function",
    "is_stable_describing_function_from_rest",
    "is_stable_frictionless",
    "is_stable_with_friction",
    "neimark_sacker_flip_crossover",
    "neimark_sacker_gain",
    "proportional_gain",
    "real_eigenvalue_gains",
    "rest_in_step",
    "sampled_map",
    "sampling_time",
    "simulate_effective_viscous",
    "simulate_sampled_p_control",
    "slide_propagate",
    "spectral_radius",
    "time_to_rest",
    "transition_matrix",
]
