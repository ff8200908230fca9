"""Where simulations run: the SimulationBackend protocol and its implementations."""

from .backend import SimulationBackend
from .local import LocalBackend

__all__ = ["LocalBackend", "SimulationBackend"]
