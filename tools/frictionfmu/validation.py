"""``fmpy.validation.validate_fmu`` over every FMU of ours (``fmi2|fmi3/*.fmu``, see :mod:`.resources`)."""

from __future__ import annotations

from pathlib import Path

from fmpy.validation import validate_fmu

from .resources import layout


def built_fmus(fmus: Path | None = None) -> list[Path]:
    """Every FMU of ours (``make fmus``'s, or the installed package's), FMI 2.0 first, sorted by name."""
    return sorted((fmus or layout().fmus).glob("fmi[23]/*.fmu"), key=lambda p: (p.parent.name, p.name))


def validate(paths: list[Path]) -> dict[Path, list[str]]:
    """The problems fmpy finds in each FMU (an empty list: none). A file fmpy cannot open is a problem."""

    out: dict[Path, list[str]] = {}
    for p in paths:
        try:
            out[p] = list(validate_fmu(str(p)))
        except Exception as exc:  # not a zip, unreadable XML, ...
            out[p] = [f"cannot be validated: {type(exc).__name__}: {exc}"]
    return out
