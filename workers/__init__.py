"""Where simulations run: the Ray backend and the choice of backend; the protocol and the
in-process backend are ``planner.simulation``'s (re-exported here).

Importing this package never imports Ray; ``RayBackend`` imports it when constructed.
"""

from planner.simulation import LocalBackend, SimulationBackend

from .ray_backend import RayBackend, RayBackendError
from .select import BACKENDS, make_backend, resolve_backend

__all__ = ["BACKENDS", "LocalBackend", "RayBackend", "RayBackendError", "SimulationBackend", "make_backend",
           "resolve_backend"]
