"""Bearer-token authentication of the API, as FastAPI dependencies.

- State-changing endpoints (observations, fits, plans: anything that could command the
  robot) depend on ``require_write``: they need ``Authorization: Bearer <api_token>``.
  With no token configured they answer 503 "no token configured", unless the settings
  allow unauthenticated writes (``robopool serve --dev``).  A configured token is always
  required, dev mode or not.
- Read-only /v1 endpoints depend on ``require_read``: open, unless ``read_auth`` is set,
  in which case they follow the same rule as writes.
- Probes and scraping (/healthz, /readyz, /metrics) and the dashboard's static files are
  always open.

Tokens are compared in constant time (``hmac.compare_digest`` on bytes).
"""

from __future__ import annotations

import hmac
from typing import Annotated

from fastapi import Depends, HTTPException, Request, status

from services.api.deps import get_settings
from services.settings import Settings

BEARER = "bearer"


def token_matches(header: str | None, token: str) -> bool:
    """True when an Authorization header carries exactly the bearer ``token``."""
    if not header:
        return False
    scheme, _, presented = header.partition(" ")
    if scheme.lower() != BEARER:
        return False
    return hmac.compare_digest(presented.strip().encode(), token.encode())


def check(settings: Settings, header: str | None) -> None:
    """Raise the HTTP error for a request that may not pass (401 or 503)."""
    if settings.api_token is None:
        if settings.allow_unauthenticated_writes:
            return
        raise HTTPException(
            status.HTTP_503_SERVICE_UNAVAILABLE,
            "no token configured: set ROBOPOOL_API_TOKEN (or run `robopool serve --dev` for local use)",
        )
    if not token_matches(header, settings.api_token.get_secret_value()):
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            "wrong bearer token" if header else "missing bearer token (Authorization: Bearer <token>)",
            headers={"WWW-Authenticate": "Bearer"},
        )


def require_write(request: Request, settings: Annotated[Settings, Depends(get_settings)]) -> None:
    check(settings, request.headers.get("authorization"))


def require_read(request: Request, settings: Annotated[Settings, Depends(get_settings)]) -> None:
    if settings.read_auth:
        check(settings, request.headers.get("authorization"))
