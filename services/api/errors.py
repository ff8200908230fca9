"""How the API answers errors: one shape, ``ErrorsOut`` (``{"detail": [{"type", "loc",
"msg"}]}``), for a body that cannot be read (400) and an invalid request (422, pydantic's
and the domain's checks alike); ``MessageOut`` (``{"detail": "..."}``) for every other
error, 413 included for bodies above the configured size.  ``ERRORS`` documents them in
the OpenAPI schema."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, HTTPException, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from services.schemas import ErrorsOut, FieldError, MessageOut


def _doc(model: type, description: str, retry: bool = False) -> dict[str, Any]:
    doc: dict[str, Any] = {"model": model, "description": description}
    if retry:
        doc["headers"] = {"Retry-After": {"description": "seconds to wait before retrying", "schema": {"type": "integer"}}}
    return doc


ERRORS: dict[int, dict[str, Any]] = {
    400: _doc(ErrorsOut, "the body could not be read (not UTF-8, not JSON)"),
    401: _doc(MessageOut, "missing or wrong bearer token") | {
        "headers": {"WWW-Authenticate": {"description": "Bearer", "schema": {"type": "string"}}}},
    404: _doc(MessageOut, "not found"),
    409: _doc(MessageOut, "conflicts with what is stored"),
    413: _doc(MessageOut, "request body larger than max_body_bytes"),
    422: _doc(ErrorsOut, "invalid request: every error, each naming its field"),
    429: _doc(MessageOut, "too many requests: retry after Retry-After seconds", retry=True),
    503: _doc(MessageOut, "not ready (the simulation backend), or no token configured", retry=True),
}
READ_ERRORS = {k: ERRORS[k] for k in (401, 503)}  # what require_read may answer
WRITE_ERRORS = {k: ERRORS[k] for k in (400, 401, 413, 422, 503)}  # a route with a body and the token


def add_error_handlers(app: FastAPI) -> None:
    """The handlers of the module docstring, and the schema's 422s in their shape."""
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(FieldError, _field_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    plain = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = _our_422s(plain())
        return app.openapi_schema

    app.openapi = openapi


def _our_422s(schema: dict[str, Any]) -> dict[str, Any]:
    """FastAPI's own 422 (``HTTPValidationError``, with ``input`` and ``ctx``) replaced by
    what the handlers answer: ``ErrorsOut``."""
    ours = {"$ref": "#/components/schemas/ErrorsOut"}
    for item in schema.get("paths", {}).values():
        for op in item.values():
            answer = op.get("responses", {}).get("422")
            if answer and answer["content"]["application/json"]["schema"] != ours:
                answer.update(description=ERRORS[422]["description"], content={"application/json": {"schema": ours}})
    components = schema.get("components", {}).get("schemas", {})
    for name in ("HTTPValidationError", "ValidationError"):
        components.pop(name, None)
    return schema


async def _http_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    headers = dict(exc.headers or {})
    if exc.status_code == 400:  # FastAPI's "There was an error parsing the body"
        body = {"detail": [{"type": "body_unreadable", "loc": ["body"], "msg": str(exc.detail)}]}
        return JSONResponse(body, status_code=400, headers=headers)
    return JSONResponse({"detail": str(exc.detail)}, status_code=exc.status_code, headers=headers)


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
