"""The planner clients the bridge plans with: ``InProcessPlanner`` (``planner.search.plan``
in this process on a simulation backend) and ``RestPlanner`` (``POST /v1/plans`` on the REST
service, polling a 202, honouring Retry-After); both are a ``PlannerClient``, a callable
from a ``PlanRequest`` to a ``PlanOut`` that raises ``PlanFailed``.

Both also ``record(opponent_id, observation)`` a human stroke seen at the table: the REST
client posts it to ``/v1/opponents/{id}/observations`` (the service's plans then use the
opponent's online model, ``services.online``); the in-process one feeds its own online
model of the opponent with the same ``services.online.observe``, and plans naming that
opponent use it."""

from __future__ import annotations

import json
import logging
import threading
import time
import urllib.error
import urllib.request
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from pydantic import ValidationError

from physics import DEFAULT_PRESET
from planner.human.model import HumanModel
from planner.human.online import OnlineHumanModel
from planner.search import plan
from planner.simulation import SimulationBackend
from services import schemas as s
from services.bridge.wire import BridgeError, validation_items
from services.convert import game_from_wire, observation_game, plan_config_from, plan_out
from services.online import DEFAULT, ONLINE, CurrentModel, observe
from services.settings import IN_PROCESS, BridgeSettings
from services.storage import utc_now

log = logging.getLogger("robopool.bridge")
REST_POLL_MAX_S = 5.0  # longest pause between polls of a running REST plan


def field_error_item(err: s.FieldError) -> BridgeError:
    """A domain check's error as an error item."""
    return BridgeError(type="value_error", loc=list(err.loc), msg=err.msg)


class PlanFailed(Exception):
    """A plan request that could not be answered: ``reason`` ``invalid`` (the request's
    fault), ``busy`` (try later) or ``failed``; ``errors`` says why."""

    def __init__(self, reason: str, errors: list[BridgeError]) -> None:
        super().__init__("; ".join(e.msg for e in errors))
        self.reason = reason
        self.errors = errors


PlannerClient = Callable[[s.PlanRequest], s.PlanOut]  # what the bridge plans with


@dataclass
class InProcessPlanner:
    """``planner.search.plan`` in this process on ``backend``; ``tuning`` overrides
    PlanConfig fields after the request's options are applied."""

    backend: SimulationBackend
    preset: str = DEFAULT_PRESET
    tuning: dict[str, Any] = field(default_factory=dict)
    human: HumanModel = field(default_factory=HumanModel)
    name: str = IN_PROCESS

    def __post_init__(self) -> None:
        self._lock = threading.Lock()
        self._online: dict[str, tuple[OnlineHumanModel, set[str]]] = {}  # per opponent: model, observation ids

    def __call__(self, request: s.PlanRequest) -> s.PlanOut:
        try:
            game = game_from_wire(request.state, self.preset)
        except s.FieldError as err:
            raise PlanFailed("invalid", [field_error_item(err)]) from None
        current = self.current(request.options.opponent_id)
        config = replace(plan_config_from(request.options, current.model), **self.tuning)
        created = utc_now()
        result = plan(game, config, self.backend)
        return plan_out(uuid.uuid4().hex, request, game.table.name, result, created,
                        current.out(request.options.opponent_id))

    def current(self, opponent_id: str | None) -> CurrentModel:
        """The model plans naming ``opponent_id`` use: its online model once a stroke of
        theirs was recorded, else ``human``."""
        with self._lock:
            entry = self._online.get(opponent_id) if opponent_id is not None else None
            if entry is None:
                return CurrentModel(DEFAULT, self.human, 0, 0)
            online, seen = entry
            return CurrentModel(ONLINE, online.model(), len(seen), len(online.kappa_seen))

    def record(self, opponent_id: str, observation: s.ObservationIn) -> None:
        """Feed a human stroke to the opponent's online model (starting from ``human``);
        an observation id seen before is skipped (a camera that repeats itself)."""
        try:
            observation_game(observation, self.preset)
        except s.FieldError as err:
            raise PlanFailed("invalid", [field_error_item(err)]) from None
        with self._lock:
            online, seen = self._online.setdefault(opponent_id, (OnlineHumanModel(self.human, self.backend), set()))
            if observation.observation_id not in seen:
                observe(online, observation, self.preset)
                seen.add(observation.observation_id)


@dataclass
class RestPlanner:
    """``POST {url}/v1/plans`` with the bearer ``token``; a 202 is polled at its Location,
    a 429 or 503 retried after Retry-After, until the request's time budget plus
    ``timeout_s`` has passed."""

    url: str
    token: str | None = None
    timeout_s: float = 30.0
    name: str = "rest"

    def __call__(self, request: s.PlanRequest) -> s.PlanOut:
        deadline = time.monotonic() + request.options.time_budget_s + self.timeout_s
        body = request.model_dump_json().encode()
        path, method = "/v1/plans", "POST"
        while True:
            code, headers, text = self._http(method, path, body if method == "POST" else None, deadline)
            if code == 200:
                try:
                    return s.PlanOut.model_validate_json(text)
                except ValidationError as err:
                    raise PlanFailed("failed", validation_items(err)) from None
            if code == 202:
                path, method = headers.get("Location") or path, "GET"
            elif code in (429, 503):
                method, path = "POST", "/v1/plans"
            elif code == 422:
                raise PlanFailed("invalid", _detail_items(text))
            else:
                raise PlanFailed("failed", [BridgeError(type="http_status", msg=f"{self.url}{path} answered {code}: {text[:500]!r}")])
            pause = min(_retry_after(headers), REST_POLL_MAX_S)
            if time.monotonic() + pause > deadline:
                kind = "busy" if code in (429, 503) else "failed"
                raise PlanFailed(kind, [BridgeError(type="timeout", msg=f"{self.url}: no plan before the deadline (last answer {code})")])
            time.sleep(pause)

    def record(self, opponent_id: str, observation: s.ObservationIn) -> None:
        """``POST /v1/opponents/{opponent_id}/observations`` (idempotent by id)."""
        path = f"/v1/opponents/{opponent_id}/observations"
        code, _, text = self._http("POST", path, observation.model_dump_json().encode(),
                                   time.monotonic() + self.timeout_s)
        if code == 422:
            raise PlanFailed("invalid", _detail_items(text))
        if code not in (200, 201):
            raise PlanFailed("failed", [BridgeError(type="http_status", msg=f"{self.url}{path} answered {code}: {text[:500]!r}")])

    def _http(self, method: str, path: str, body: bytes | None, deadline: float) -> tuple[int, Any, bytes]:
        headers = {"Content-Type": "application/json", "Accept": "application/json"}
        if self.token:
            headers["Authorization"] = f"Bearer {self.token}"
        req = urllib.request.Request(self.url + path, data=body, method=method, headers=headers)
        timeout = max(1.0, deadline - time.monotonic())
        try:
            with urllib.request.urlopen(req, timeout=timeout) as resp:
                return resp.status, resp.headers, resp.read()
        except urllib.error.HTTPError as err:
            return err.code, err.headers, err.read()
        except (urllib.error.URLError, TimeoutError, OSError) as err:
            raise PlanFailed("failed", [BridgeError(type="unreachable", msg=f"{self.url}{path}: {err}")]) from None


def _retry_after(headers: Any) -> float:
    try:
        return max(0.1, float(headers.get("Retry-After", "1")))
    except ValueError:
        return 1.0


def _detail_items(text: bytes) -> list[BridgeError]:
    """The REST API's error body as error items (``detail``: a list of entries or a string)."""
    try:
        detail = json.loads(text)["detail"]
        if isinstance(detail, str):
            return [BridgeError(type="value_error", msg=detail)]
        return [BridgeError(type=d["type"], loc=[x for x in d["loc"] if x != "body"], msg=d["msg"]) for d in detail]
    except (ValueError, KeyError, TypeError):
        return [BridgeError(type="value_error", msg=text[:500].decode(errors="replace"))]


def make_planner(settings: BridgeSettings, backend: SimulationBackend | None = None) -> PlannerClient:
    """The planner ``settings.planner`` names; in-process plans run on ``backend``."""
    if settings.planner == IN_PROCESS:
        if backend is None:
            raise ValueError("the in-process planner needs a simulation backend")
        return InProcessPlanner(backend, settings.preset, settings.tuning.overrides())
    if settings.tuning.overrides():
        log.warning("tuning %s ignored: the REST service plans with its own configuration", settings.tuning.overrides())
    token = settings.api_token.get_secret_value() if settings.api_token else None
    return RestPlanner(settings.planner, token, settings.http_timeout_s)
