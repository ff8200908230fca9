"""How the API answers bad requests: one 422 shape for pydantic's and the domain's errors,
and 413 for bodies above the configured size."""

from __future__ import annotations

from fastapi import FastAPI, HTTPException, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from services.schemas import FieldError


def add_error_handlers(app: FastAPI) -> None:
    """422 ``{"detail": [{"type", "loc", "msg"}, ...]}`` for both kinds of invalid request."""
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(FieldError, _field_error)


def _error_item(err: dict) -> dict:
    """An error entry without the offending input (it may be large, or NaN, which JSON
    cannot carry)."""
    return {"type": err["type"], "loc": list(err["loc"]), "msg": err["msg"]}


async def _validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    return JSONResponse({"detail": [_error_item(e) for e in exc.errors()]}, status_code=422)


async def _field_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, FieldError)
    loc = list(exc.loc) if exc.loc and exc.loc[0] in ("query", "path") else ["body", *exc.loc]
    return JSONResponse({"detail": [{"type": "value_error", "loc": loc, "msg": exc.msg}]}, status_code=422)


def retry(code: int, detail: str, seconds: int) -> JSONResponse:
    """An error answer asking the client to retry after ``seconds``."""
    return JSONResponse({"detail": detail}, status_code=code, headers={"Retry-After": str(seconds)})


class BodyLimitMiddleware:
    """Refuse request bodies above ``max_bytes`` with 413: at once from Content-Length, or
    while reading a chunked body (the endpoint then never sees it)."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        length = dict(scope["headers"]).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.max_bytes):
            await JSONResponse({"detail": self._message()}, status_code=413)(scope, receive, send)
            return
        seen = 0

        async def limited_receive() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes:
                    raise HTTPException(413, self._message())
            return message

        await self.app(scope, limited_receive, send)

    def _message(self) -> str:
        return f"request body larger than {self.max_bytes} bytes (ROBOPOOL_MAX_BODY_BYTES)"
