"""Where a plan's simulations run: ``local`` | ``ray`` | ``auto``, chosen in one place (SPEC §11).

The service's settings (``ROBOPOOL_BACKEND``, ``ROBOPOOL_RAY_ADDRESS``) and the CLI's
``--backend`` flag both end here.  ``auto`` means Ray when a cluster address is configured
(the argument, else the ``RAY_ADDRESS`` environment variable Ray itself uses), in-process
otherwise.  ``ray`` without an address starts a private local cluster.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from planner.simulation import LocalBackend, SimulationBackend

from .ray_backend import RayBackend

BACKENDS = ("local", "ray", "auto")


def resolve_backend(kind: str, address: str | None = None,
                    environ: Mapping[str, str] | None = None) -> tuple[str, str | None]:
    """``(kind, address)`` with ``auto`` decided and the address taken from ``RAY_ADDRESS``
    when none is given: ``("local", None)`` or ``("ray", address or None)``."""
    if kind not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {kind!r}")
    env = os.environ if environ is None else environ
    address = address or env.get("RAY_ADDRESS") or None
    if kind == "auto":
        kind = "ray" if address else "local"
    return kind, address if kind == "ray" else None


def make_backend(kind: str = "auto", *, address: str | None = None, num_cpus: int | None = None,
                 threads: int = 1, policy: str = "fail", **ray_options) -> SimulationBackend:
    """The backend ``kind`` asks for.

    ``threads``: numba threads of the in-process backend (and of the Ray backend's local
    fallback); ``num_cpus``, ``policy`` (``fail`` | ``fallback-local``) and ``ray_options``
    (``batch_size``, ``timeout``, ``auth_mode``, …) go to ``RayBackend``.  The caller owns the
    backend and calls ``close()``.
    """
    kind, address = resolve_backend(kind, address)
    if kind == "local":
        return LocalBackend(threads=threads)
    return RayBackend(address, num_cpus=num_cpus, policy=policy, local_threads=threads, **ray_options)


__all__ = ["BACKENDS", "make_backend", "resolve_backend"]
