"""Structured logs of the service: one JSON object per line, with the request id and the
plan id of the request being served (issue 16).

- ``RequestIdMiddleware`` takes the request's ``X-Request-ID`` (or makes one), echoes it in
  the response, and logs one ``robopool.access`` line per request (method, route, status,
  milliseconds, client, and the plan the request created, cancelled or read);
- ``bind_plan`` attaches a plan id to the request being served (the routes call it);
- ``JsonFormatter`` writes every record as JSON with ``request_id`` / ``plan_id`` from the
  request's context and the fields a call passes in ``extra``;
- ``log_config`` is the ``logging.config.dictConfig`` of ``robopool serve`` (uvicorn's own
  loggers included; its access log is replaced by ours).
"""

from __future__ import annotations

import contextvars
import json
import logging
import re
import time
import uuid
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

REQUEST_ID_HEADER = "x-request-id"
REQUEST_ID_PATTERN = re.compile(r"^[A-Za-z0-9._:-]{1,128}$")  # safe to echo and to log
_request: contextvars.ContextVar[dict[str, Any] | None] = contextvars.ContextVar("robopool_request", default=None)
_STANDARD = set(logging.makeLogRecord({}).__dict__) | {"message", "asctime", "taskName"}


def bind_plan(plan_id: str) -> None:
    """Name the plan of the request being served (in its access line and later records)."""
    context = _request.get()
    if context is not None:
        context["plan_id"] = plan_id


def request_id() -> str | None:
    context = _request.get()
    return None if context is None else context["request_id"]


class JsonFormatter(logging.Formatter):
    """``{"ts", "level", "logger", "msg", "request_id"?, "plan_id"?, ...extra, "exc"?}``."""

    def format(self, record: logging.LogRecord) -> str:
        out: dict[str, Any] = {
            "ts": time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(record.created)) + f".{int(record.msecs):03d}Z",
            "level": record.levelname.lower(), "logger": record.name, "msg": record.getMessage(),
        }
        context = _request.get()
        if context is not None:
            out.update({k: v for k, v in context.items() if v is not None})
        out.update({k: v for k, v in record.__dict__.items() if k not in _STANDARD and not k.startswith("_")})
        if record.exc_info:
            out["exc"] = self.formatException(record.exc_info)
        return json.dumps(out, default=str)


class RequestIdMiddleware:
    """Accept or make the request id, echo it, log the request when it ends."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app
        self.log = logging.getLogger("robopool.access")

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        given = dict(scope["headers"]).get(REQUEST_ID_HEADER.encode(), b"").decode("latin-1")
        rid = given if REQUEST_ID_PATTERN.match(given) else uuid.uuid4().hex
        context = {"request_id": rid, "plan_id": None}
        token = _request.set(context)
        status = 500
        start = time.perf_counter()

        async def send_with_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                message["headers"] = [*message.get("headers", []), (REQUEST_ID_HEADER.encode(), rid.encode())]
            await send(message)

        try:
            await self.app(scope, receive, send_with_id)
        finally:
            route = getattr(scope.get("route"), "path", None) or scope["path"]
            client = scope.get("client")
            self.log.info("%s %s %d", scope["method"], route, status, extra={
                "method": scope["method"], "route": route, "path": scope["path"], "status": status,
                "ms": round(1000 * (time.perf_counter() - start), 2), "client": client[0] if client else None,
            })
            _request.reset(token)


def log_config(level: str = "info") -> dict[str, Any]:
    """dictConfig of ``robopool serve``: JSON lines on stderr for robopool's and uvicorn's
    loggers (uvicorn's access log off: ``robopool.access`` has the request ids)."""
    handler = {"class": "logging.StreamHandler", "formatter": "json", "stream": "ext://sys.stderr"}
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "formatters": {"json": {"()": JsonFormatter}},
        "handlers": {"json": handler},
        "loggers": {
            "robopool": {"handlers": ["json"], "level": level.upper(), "propagate": False},
            "uvicorn": {"handlers": ["json"], "level": level.upper(), "propagate": False},
            "uvicorn.access": {"handlers": [], "level": "WARNING", "propagate": False},
            "workers": {"handlers": ["json"], "level": level.upper(), "propagate": False},
        },
    }
