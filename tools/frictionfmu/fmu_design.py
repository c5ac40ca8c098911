"""The PulseSequencer FMU's own design of a first move, read back from the built FMU.

The FMU designs every move with one procedure (``src_c/control/pulse_move.c``: the paper's iteration, its secant
variant and the scan over the coast time; the feasible design with the least Tf is kept; a refusal names the
binding constraint). ``frictionfmu design`` reports that design by instantiating the FMU with the move's
parameters and ending its initialization, so the command and the FMU cannot disagree.
"""

from __future__ import annotations

from dataclasses import dataclass

from .fmu import FmuError, Slave, fmu_path


@dataclass(frozen=True)
class SequencerDesign:
    """What the PulseSequencer designed at exitInitializationMode.

    Attributes
    ----------
    accepted : bool
        A move is played (status 0, or 7: Eq. 44 violated with compensation = 0, played with a warning).
    A : tuple of 4 float
        Amplitudes A0..A3 [N] (NaN if refused).
    Tc, Tf : float
        Coast and final time [s] (NaN if refused).
    status : int
        The FMU's ``status`` output (0 ok), or -1 if refused.
    refusal : str
        The FMU's reason for refusing (it names the binding constraint), else ``""``.
    events : tuple of str
        The FMU's logEvents messages (the kept design and its alternatives).
    """

    accepted: bool
    A: tuple[float, float, float, float]
    Tc: float
    Tf: float
    status: int
    refusal: str
    events: tuple[str, ...]


def sequencer_design(parameters: dict[str, float], fmi_version: int = 2) -> SequencerDesign:
    """Instantiate the PulseSequencer with ``parameters`` (its variable names) and read its first-move design.

    Raises :class:`~frictionfmu.fmu.FmuNotBuiltError` (a ScenarioError) if the FMU is not built (``make fmus``).
    """
    slave = Slave(fmu_path("PulseSequencer", fmi_version), "design", logging_on=True)
    nan = float("nan")
    try:
        slave.setup(0.0, None, parameters)
        try:
            slave.exit_init()
        except FmuError as exc:
            reason = str(exc).split("exitInitializationMode failed: ")[-1]
            return SequencerDesign(False, (nan, nan, nan, nan), nan, nan, -1, reason, _events(slave))
        A = (slave.get("A0"), slave.get("A1"), slave.get("A2"), slave.get("A3"))
        return SequencerDesign(True, A, slave.get("Tc"), slave.get("Tf"), int(slave.get("status")), "",
                               _events(slave))
    finally:
        slave.free()


def _events(slave: Slave) -> tuple[str, ...]:
    """The logEvents messages the slave has logged so far."""
    return tuple(m for _, c, m in slave.log if c == "logEvents")
