"""frictionfmu: FMI co-simulation components for precision motion control under friction."""

__version__ = "0.1.0"
