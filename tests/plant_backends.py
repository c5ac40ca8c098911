"""Run the friction plants through interchangeable backends.

A backend runs one plant (``"FrictionMass"`` or ``"FloatingOscillator"``) from an initial state under a
per-step input ``u(t) = u0[i] + du[i] (t - t_i)`` on ``t_i = t0 + i h`` and returns every communication point
plus the stick/slip events. :class:`CoreBackend` calls the pure C cores (``src_c/friction``) through cffi;
FMU-based backends are meant to implement the same :class:`PlantBackend` protocol.

Example
-------
>>> run = CoreBackend().run("FrictionMass", {"m": 1.0, "b": 0.0, "fc": 1.0, "fs": 1.5},
...                         {"x": 0.0, "v": 1.0}, np.zeros(10), np.zeros(10), 0.1)
>>> run.event_times            # the mass stops at t = m v0 / fc = 1 s
array([1.])
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Protocol

import numpy as np
from ccore import ROOT, load_core

FRICTION_DIR = ROOT / "src_c" / "friction"

#: Public headers of the friction core, in include order (their text, minus preprocessor lines, is the cdef).
CORE_HEADERS = (
    "fr_stickslip.h",
    "fr_modal.h",
    "fr_roots.h",
    "fr_events.h",
    "fr_params.h",
    "fosc_params.h",
    "friction_mass.h",
    "floating_oscillator.h",
)

#: Mode codes (fr_stickslip.h).
SLIDING_BACKWARD, STUCK, SLIDING_FORWARD = -1, 0, 1


@dataclass(frozen=True)
class PlantSpec:
    """Names of a plant's parameters, initial state and recorded outputs (the papers' symbols).

    ``outputs`` are in the order of the C state struct, where they follow the time ``t``.
    """

    params: tuple[str, ...]
    initial: tuple[str, ...]
    outputs: tuple[str, ...]


PLANTS: dict[str, PlantSpec] = {
    # Budai & Kovacs (2017) Eq. 1: m x'' + b x' + f = u
    "FrictionMass": PlantSpec(("m", "b", "fc", "fs"), ("x", "v"), ("x", "v", "a", "f")),
    # Kim & Singh (2005) Eq. 1-8, friction on mass 1, spring k and damper c between the masses
    "FloatingOscillator": PlantSpec(
        ("m1", "m2", "k", "c", "fc", "fs"),
        ("x1", "v1", "x2", "v2"),
        ("x1", "v1", "x2", "v2", "a1", "a2", "f", "theta", "dtheta", "q", "dq"),
    ),
}


@dataclass
class PlantRun:
    """Result of one run, sampled at the ``n + 1`` communication points ``t[0] = t0 ... t[n]``.

    Attributes
    ----------
    t : ndarray, shape (n+1,)
        Communication times [s].
    states : dict of str to ndarray, shape (n+1,)
        Every output of :data:`PLANTS` ``[plant].outputs`` (SI units).
    mode : ndarray of int, shape (n+1,)
        -1 sliding backward, 0 stuck, +1 sliding forward.
    f : ndarray, shape (n+1,)
        Dry friction force [N] (Coulomb while sliding, holding force while stuck).
    events : list of (t, old_mode, new_mode)
        Every mode change, in order.
    """

    t: np.ndarray
    states: dict[str, np.ndarray]
    mode: np.ndarray
    f: np.ndarray
    events: list[tuple[float, int, int]] = field(default_factory=list)

    @property
    def event_times(self) -> np.ndarray:
        """Times of the mode changes [s]."""
        return np.array([e[0] for e in self.events], dtype=float)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.states[name]


class PlantBackend(Protocol):
    """Something that can run a friction plant step by step."""

    name: str

    def run(
        self,
        plant: str,
        params: Mapping[str, float],
        initial: Mapping[str, float],
        u0: Sequence[float] | np.ndarray,
        du: Sequence[float] | np.ndarray,
        h: float,
        t0: float = 0.0,
    ) -> PlantRun:
        """Run ``len(u0)`` steps of size ``h`` from ``t0``; step i applies ``u0[i] + du[i] (t - t0 - i h)``.

        ``initial`` holds the initial state (missing entries are zero); the input at ``t0`` is ``u0[0]``.
        Raises ValueError for invalid parameters (message from the plant) and RuntimeError if a step fails.
        """
        ...


def core_cdef() -> str:
    """The C declarations of the friction core, taken from its public headers.

    Preprocessor lines are dropped, except ``#define NAME <integer>`` constants, which cffi understands.
    """
    text = []
    for name in CORE_HEADERS:
        for line in (FRICTION_DIR / name).read_text().splitlines():
            if not line.lstrip().startswith("#") or re.fullmatch(r"#define \w+ \d+", line.strip()):
                text.append(line)
    return "\n".join(text)


@cache
def core():
    """(ffi, lib) of the friction core, built once per session."""
    return load_core(core_cdef())


#: Parameters a plant takes beside those of :data:`PLANTS` (0 when not given): b1, viscous friction on mass 1.
OPTIONAL_PARAMS: dict[str, tuple[str, ...]] = {"FrictionMass": (), "FloatingOscillator": ("b1",)}


def _optional(plant: str, params: Mapping[str, float]) -> dict[str, float]:
    return {k: float(params[k]) for k in OPTIONAL_PARAMS[plant] if k in params}


class CoreBackend:
    """Runs the plants by calling the C cores directly (cffi, ABI mode)."""

    name = "core"

    def run(self, plant, params, initial, u0, du, h, t0=0.0):
        """See :meth:`PlantBackend.run`."""
        ffi, lib = core()
        spec = PLANTS[plant]
        u0 = np.asarray(u0, dtype=float)
        du = np.broadcast_to(np.asarray(du, dtype=float), u0.shape)
        n = u0.size
        x0 = {k: float(initial.get(k, 0.0)) for k in spec.initial}
        msg = ffi.new("char[256]")
        if plant == "FrictionMass":
            p = ffi.new("FrictionMassParams *", {k: float(params[k]) for k in spec.params})
            if lib.frmass_check_params(p, msg, 256):
                raise ValueError(ffi.string(msg).decode())
            s = ffi.new("FrictionMassState *")
            lib.frmass_init(s, p, t0, x0["x"], x0["v"], float(u0[0]) if n else 0.0)
            step = lib.frmass_step
        elif plant == "FloatingOscillator":
            values = {**_optional(plant, params), **{k: float(params[k]) for k in spec.params}}
            p = ffi.new("FloatingOscillatorParams *", values)
            if lib.fosc_check_params(p, msg, 256):
                raise ValueError(ffi.string(msg).decode())
            s = ffi.new("FloatingOscillatorState *")
            lib.fosc_init(s, p, t0, x0["x1"], x0["v1"], x0["x2"], x0["v2"], float(u0[0]) if n else 0.0)
            step = lib.fosc_step
        else:
            raise KeyError(f"unknown plant {plant!r}; known: {sorted(PLANTS)}")

        events: list[tuple[float, int, int]] = []

        @ffi.callback("FrEventFn")
        def on_event(ctx, t, old, new):
            events.append((t, old, new))

        s.on_event = on_event
        # the state struct starts with the time and the outputs, contiguous doubles: copy them in one go
        stype = ffi.typeof(s).item
        fields = ("t", *spec.outputs)
        for j, name in enumerate(fields):
            assert ffi.offsetof(stype, name) == 8 * j, f"{stype.cname}.{name} is not where expected"
        nbytes = 8 * len(fields)
        buf = ffi.buffer(s, nbytes)
        raw = bytearray(buf[:])
        modes = [s.mode]
        for i in range(n):
            rc = step(s, p, t0 + i * h, h, float(u0[i]), float(du[i]))
            if rc != 0:
                raise RuntimeError(f"{plant} step {i} at t = {t0 + i * h!r} failed with status {rc}")
            raw += buf[:]
            modes.append(s.mode)
        cols = np.frombuffer(bytes(raw), dtype=np.float64).reshape(n + 1, len(fields)).T.copy()
        states = {name: cols[j] for j, name in enumerate(fields[1:], start=1)}
        mode = np.array(modes, dtype=int)
        return PlantRun(t=cols[0], states=states, mode=mode, f=states["f"], events=events)


def run_plant(
    plant: str,
    params: Mapping[str, float],
    initial: Mapping[str, float],
    u0,
    du,
    h: float,
    t0: float = 0.0,
    backend: PlantBackend | None = None,
) -> PlantRun:
    """Run a plant with ``backend`` (default: :class:`CoreBackend`). See :meth:`PlantBackend.run`."""
    return (backend or CoreBackend()).run(plant, params, initial, u0, du, h, t0)


def zoh_on_grid(values: np.ndarray, h_grid: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-step (u0, du) for steps of size ``h`` of an input held constant on a coarser grid ``h_grid``."""
    ratio = round(h_grid / h)
    if abs(ratio * h - h_grid) > 1e-12 * h_grid or ratio < 1:
        raise ValueError("h_grid must be an integer multiple of h")
    u0 = np.repeat(np.asarray(values, dtype=float), ratio)
    return u0, np.zeros_like(u0)
