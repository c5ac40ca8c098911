"""``fmpy.validation.validate_fmu`` over every built FMU (``build/fmus/fmi2|fmi3/*.fmu``)."""

from __future__ import annotations

from pathlib import Path

from fmpy.validation import validate_fmu

from .fmu import REPO


def built_fmus(root: Path = REPO) -> list[Path]:
    """Every FMU that ``make fmus`` built, FMI 2.0 first, sorted by name."""
    return sorted((root / "build" / "fmus").glob("fmi[23]/*.fmu"), key=lambda p: (p.parent.name, p.name))


def validate(paths: list[Path]) -> dict[Path, list[str]]:
    """The problems fmpy finds in each FMU (an empty list: none). A file fmpy cannot open is a problem."""

    out: dict[Path, list[str]] = {}
    for p in paths:
        try:
            out[p] = list(validate_fmu(str(p)))
        except Exception as exc:  # not a zip, unreadable XML, ...
            out[p] = [f"cannot be validated: {type(exc).__name__}: {exc}"]
    return out
