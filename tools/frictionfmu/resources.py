"""Where our FMUs and scenario files are: inside the installed package, or in a source checkout.

One rule, decided here for every caller (:mod:`frictionfmu.fmu`, the CLI, the studies, validation):

- **installed** (``pip install .`` or a wheel): the wheel build (scikit-build-core, ``CMakeLists.txt``) puts
  the FMUs under ``frictionfmu/fmus/fmi2|fmi3/<Name>.fmu`` and the scenarios under ``frictionfmu/scenarios/``
  inside the package. Their presence is what marks an installed package.
- **checkout** (``make venv``: an editable install of ``tools/frictionfmu``): ``make fmus`` builds the FMUs
  into ``<checkout>/build/fmus/``; the scenarios are ``<checkout>/scenarios/``. The editable install carries
  no FMUs, so nothing is rebuilt at import.

The module imports nothing of the package (it is the lowest layer).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Layout:
    """Where one installation keeps its data.

    kind : ``"installed"`` or ``"checkout"``
    fmus : folder holding ``fmi2/`` and ``fmi3/`` with ``<Name>.fmu``
    scenarios : folder of the scenario files (``<paper>/<case>.toml``)
    root : the checkout's root (e.g. for the native loop's sources), or None when installed
    """

    kind: str
    fmus: Path
    scenarios: Path
    root: Path | None

    def fmu(self, name: str, fmi_version: int) -> Path:
        """The path of our FMU ``name`` for FMI ``fmi_version`` (2 or 3); it may not exist (not built)."""
        if fmi_version not in (2, 3):
            raise ValueError(f"fmi_version = {fmi_version!r}: must be 2 or 3")
        return self.fmus / f"fmi{fmi_version}" / f"{name}.fmu"

    def how_to_build(self) -> str:
        """What a user does when one of our FMUs is missing."""
        if self.kind == "checkout":
            return "run 'make fmus' to build ours"
        return f"this installation of frictionfmu has no FMUs under {self.fmus}; reinstall it from a wheel"


def _checkout_root() -> Path | None:
    root = PACKAGE.parents[1]  # <checkout>/tools/frictionfmu
    return root if (root / "CMakeLists.txt").is_file() and (root / "fmus").is_dir() else None


@lru_cache(maxsize=1)
def layout() -> Layout:
    """The layout of this installation (see the module docstring for the rule)."""
    if (PACKAGE / "fmus").is_dir():
        return Layout("installed", PACKAGE / "fmus", PACKAGE / "scenarios", None)
    root = _checkout_root()
    if root is not None:
        return Layout("checkout", root / "build" / "fmus", root / "scenarios", root)
    # neither: an installation without its data (e.g. a plain copy of the sources); name where we looked
    return Layout("installed", PACKAGE / "fmus", PACKAGE / "scenarios", None)
