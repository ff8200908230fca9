"""One real private Ray cluster (2 CPUs) shared by the whole session; after the session no
process of it may be left."""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import sys

import pytest
from ray_helpers import stop_processes, wait_gone

# Ray fixes its auth mode at first import: token auth, with a token for this session only
# (so nothing is written to ~/.ray), shared by the session cluster, `ray start` nodes and
# subprocess drivers through the environment.
if "ray" not in sys.modules:
    os.environ["RAY_AUTH_MODE"] = "token"
os.environ.setdefault("RAY_AUTH_TOKEN", secrets.token_hex(32))
os.environ["RAY_USAGE_STATS_ENABLED"] = "0"

SESSION_TEMP = f"/tmp/rp-t{os.getpid()}"


# -- the session cluster -----------------------------------------------------------------

def _service_sigterm(signum, frame):
    """Stands for a service's graceful-shutdown handler, installed before Ray starts."""
    raise SystemExit(128 + signum)


@pytest.fixture(scope="session")
def sigterm_handler():
    """The SIGTERM handler this process had before the session cluster started."""
    previous = signal.signal(signal.SIGTERM, _service_sigterm)
    yield _service_sigterm
    signal.signal(signal.SIGTERM, previous)


@pytest.fixture(scope="session")
def session_ray(sigterm_handler):
    """A ``RayBackend`` owning a private 2-CPU cluster; after the session, no process of it
    may be left."""
    from workers.ray_backend import RayBackend

    backend = RayBackend(num_cpus=2, batch_size=1000, temp_dir=SESSION_TEMP, auth_mode="token")
    try:
        yield backend
    finally:
        backend.close()
        left = wait_gone(SESSION_TEMP)
        stop_processes(left)
        shutil.rmtree(SESSION_TEMP, ignore_errors=True)  # the session's logs and sockets
        assert not left, f"Ray processes left behind after close(): {sorted(left)}"


@pytest.fixture
def ray_backend(session_ray):
    """The session backend, its tunable knobs put back after the test."""
    knobs = ("batch_size", "min_batch", "max_in_flight", "policy", "timeout")
    saved = {k: getattr(session_ray, k) for k in knobs}
    yield session_ray
    for k, v in saved.items():
        setattr(session_ray, k, v)
