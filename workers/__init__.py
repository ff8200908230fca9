"""Where simulations run: the SimulationBackend protocol and its implementations.

Importing this package never imports Ray; ``RayBackend`` imports it when constructed.
"""

from .backend import SimulationBackend
from .local import LocalBackend
from .ray_backend import RayBackend, RayBackendError
from .select import BACKENDS, make_backend, resolve_backend

__all__ = ["BACKENDS", "LocalBackend", "RayBackend", "RayBackendError", "SimulationBackend", "make_backend",
           "resolve_backend"]
