"""Backend selection: ``local`` | ``ray`` | ``auto`` from one place (SPEC §11)."""

from __future__ import annotations

import pytest

from workers import BACKENDS, LocalBackend, make_backend, resolve_backend


@pytest.mark.parametrize(("kind", "address", "env", "want"), [
    ("auto", None, {}, ("local", None)),
    ("auto", None, {"RAY_ADDRESS": "10.0.0.5:6379"}, ("ray", "10.0.0.5:6379")),
    ("auto", "h:1", {"RAY_ADDRESS": "10.0.0.5:6379"}, ("ray", "h:1")),  # the setting wins
    ("auto", "", {"RAY_ADDRESS": ""}, ("local", None)),                  # empty means unset
    ("ray", None, {}, ("ray", None)),                                    # a private local cluster
    ("local", "h:1", {"RAY_ADDRESS": "h:2"}, ("local", None)),
])
def test_resolve(kind, address, env, want):
    assert resolve_backend(kind, address, env) == want


def test_unknown_backend_is_named():
    with pytest.raises(ValueError, match="backend must be one of"):
        resolve_backend("dask")
    assert BACKENDS == ("local", "ray", "auto")


def test_local_backend_gets_its_threads(monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    backend = make_backend("auto", threads=2)
    assert isinstance(backend, LocalBackend) and backend.threads == 2
