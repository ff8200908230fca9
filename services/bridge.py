"""The Zenoh bridge between the robot's processes and the planner (``robopool bridge``,
GitHub issue 6).  Keys and messages: ``services.bridge_wire``.

One ``Bridge`` owns the declarations of one table on one Zenoh session (STYLE principle 10):

- subscriber on the perception key: ``on_state`` decodes the camera's message, rejects it
  when malformed, invalid (the REST API's checks: ``services.schemas.game_input_from``) or
  stale, and otherwise, when the robot is to move, hands the state to the turn worker;
- the turn worker plans one state at a time, newest first (a state that arrives while a
  plan runs replaces the waiting one; a plan whose state was superseded is dropped), and
  publishes the ``StrokeCommand`` on the actuation key.  The same state seen again (the
  camera repeats itself) gets the same command again without a new plan;
- queryable on the plan key: ``on_plan_query`` plans the ``PlanRequest`` in the query on a
  small pool (at most ``max_queries`` at once; beyond that an immediate ``busy`` error reply);
- every decision and error is published on the events key; the bridge keeps running.

Planning happens in-process (``InProcessPlanner``: ``planner.search.plan`` on a simulation
backend, with the service's own request → config → response converters) or on the REST
service (``RestPlanner``: ``POST /v1/plans``, polling a 202, honouring Retry-After).
"""

from __future__ import annotations

import json
import logging
import threading
import time
import urllib.error
import urllib.request
import uuid
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, SecretStr, ValidationError, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from physics.table import DEFAULT_PRESET, PRESETS
from planner.human_model import HumanModel
from planner.search import plan
from services import schemas as s
from services.bridge_wire import (
    BridgeEvent,
    ErrorItem,
    ErrorOut,
    Keys,
    MessageError,
    PerceptionState,
    StrokeCommand,
    decode,
    encode,
    validation_items,
)
from services.plans import game_state_from, plan_config_from, plan_out
from services.storage import utc_now
from workers.backend import SimulationBackend

log = logging.getLogger("robopool.bridge")
IN_PROCESS = "in-process"
REST_POLL_MAX_S = 5.0  # longest pause between polls of a running REST plan


class PlanTuning(BaseModel):
    """In-process only: planner knobs beyond the API's PlanOptions (planner.search.PlanConfig
    fields; unset = the planner's defaults).  Small values make plans fast and shallow."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    samples: int | None = Field(None, ge=1, description="noisy executions per candidate")
    candidates: int | None = Field(None, ge=1, description="pots kept per node")
    intensities: tuple[float, ...] | None = Field(None, min_length=1, description="factors of the default impulse")
    safeties: int | None = Field(None, ge=0)
    placements: int | None = Field(None, ge=1)
    w: float | None = Field(None, ge=0, description="weight of the game against balls")

    def overrides(self) -> dict[str, Any]:
        return {k: v for k, v in self.model_dump().items() if v is not None}


class BridgeSettings(BaseSettings):
    """The bridge's configuration, from ``ROBOPOOL_BRIDGE_*`` (``ROBOPOOL_BRIDGE_OPTIONS`` and
    ``_TUNING`` as JSON objects) and ``ROBOPOOL_API_TOKEN``; the command line overrides."""

    model_config = SettingsConfigDict(env_prefix="ROBOPOOL_BRIDGE_", frozen=True, populate_by_name=True)

    table: str = Field("default", pattern=s.ID_PATTERN, description="the physical table: the {table} of the keys")
    planner: str = Field(IN_PROCESS, description=f"'{IN_PROCESS}', or the REST service's base URL (http://host:port)")
    robot_player: Literal[0, 1] = Field(0, description="which player of the game state the robot is")
    options: s.PlanOptions = Field(default_factory=s.PlanOptions, description="options of the plans for the robot's turns")
    tuning: PlanTuning = Field(default_factory=PlanTuning)
    preset: str = Field(DEFAULT_PRESET, description="table preset of states that name none")
    backend: Literal["local", "ray", "auto"] = "local"
    threads: int = Field(1, ge=1, description="numba threads of the in-process backend")
    max_queries: int = Field(2, ge=1, description="plan queries computed or waiting at once; more get 'busy'")
    http_timeout_s: float = Field(30.0, gt=0, description="REST: how long past the time budget to wait for a plan")
    api_token: SecretStr | None = Field(None, validation_alias="ROBOPOOL_API_TOKEN")

    @field_validator("planner")
    @classmethod
    def _planner(cls, value: str) -> str:
        if value != IN_PROCESS and not value.startswith(("http://", "https://")):
            raise ValueError(f"planner must be '{IN_PROCESS}' or an http(s):// URL of the REST service, got {value!r}")
        return value.rstrip("/")

    @field_validator("preset")
    @classmethod
    def _preset(cls, value: str) -> str:
        if value not in PRESETS:
            raise ValueError(f"unknown table preset {value!r}; choose one of {sorted(PRESETS)}")
        return value


# ---------------------------------------------------------------- planners


class PlanFailed(Exception):
    """A plan request that could not be answered: ``reason`` ``invalid`` (the request's
    fault), ``busy`` (try later) or ``failed``; ``errors`` says why."""

    def __init__(self, reason: str, errors: list[ErrorItem]) -> None:
        super().__init__("; ".join(e.msg for e in errors))
        self.reason = reason
        self.errors = errors


Planner = Callable[[s.PlanRequest], s.PlanResponse]


@dataclass
class InProcessPlanner:
    """``planner.search.plan`` in this process on ``backend``; ``tuning`` overrides
    PlanConfig fields after the request's options are applied."""

    backend: SimulationBackend
    preset: str = DEFAULT_PRESET
    tuning: dict[str, Any] = field(default_factory=dict)
    human: HumanModel = field(default_factory=HumanModel)
    name: str = IN_PROCESS

    def __call__(self, request: s.PlanRequest) -> s.PlanResponse:
        try:
            game = s.game_input_from(request.state, self.preset)
        except s.FieldError as err:
            raise PlanFailed("invalid", [ErrorItem(type="value_error", loc=list(err.loc), msg=err.msg)]) from None
        config = replace(plan_config_from(request.options, self.human), **self.tuning)
        created = utc_now()
        result = plan(game_state_from(game), config, self.backend)
        return plan_out(uuid.uuid4().hex, request, game.table.name, result, created)


@dataclass
class RestPlanner:
    """``POST {url}/v1/plans`` with the bearer ``token``; a 202 is polled at its Location,
    a 429 or 503 retried after Retry-After, until the request's time budget plus
    ``timeout_s`` has passed."""

    url: str
    token: str | None = None
    timeout_s: float = 30.0
    name: str = "rest"

    def __call__(self, request: s.PlanRequest) -> s.PlanResponse:
        deadline = time.monotonic() + request.options.time_budget_s + self.timeout_s
        body = request.model_dump_json().encode()
        path, method = "/v1/plans", "POST"
        while True:
            code, headers, text = self._http(method, path, body if method == "POST" else None, deadline)
            if code == 200:
                try:
                    return s.PlanResponse.model_validate_json(text)
                except ValidationError as err:
                    raise PlanFailed("failed", validation_items(err)) from None
            if code == 202:
                path, method = headers.get("Location") or path, "GET"
            elif code in (429, 503):
                method, path = "POST", "/v1/plans"
            elif code == 422:
                raise PlanFailed("invalid", _detail_items(text))
            else:
                raise PlanFailed("failed", [ErrorItem(type="http_status", msg=f"{self.url}{path} answered {code}: {text[:500]!r}")])
            pause = min(_retry_after(headers), REST_POLL_MAX_S)
            if time.monotonic() + pause > deadline:
                kind = "busy" if code in (429, 503) else "failed"
                raise PlanFailed(kind, [ErrorItem(type="timeout", msg=f"{self.url}: no plan before the deadline (last answer {code})")])
            time.sleep(pause)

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
            raise PlanFailed("failed", [ErrorItem(type="unreachable", msg=f"{self.url}{path}: {err}")]) from None


def _retry_after(headers: Any) -> float:
    try:
        return max(0.1, float(headers.get("Retry-After", "1")))
    except ValueError:
        return 1.0


def _detail_items(text: bytes) -> list[ErrorItem]:
    """The REST API's error body as error items (``detail``: a list of entries or a string)."""
    try:
        detail = json.loads(text)["detail"]
        if isinstance(detail, str):
            return [ErrorItem(type="value_error", msg=detail)]
        return [ErrorItem(type=d["type"], loc=[x for x in d["loc"] if x != "body"], msg=d["msg"]) for d in detail]
    except (ValueError, KeyError, TypeError):
        return [ErrorItem(type="value_error", msg=text[:500].decode(errors="replace"))]


def make_planner(settings: BridgeSettings, backend: SimulationBackend | None = None) -> Planner:
    """The planner ``settings.planner`` names; in-process plans run on ``backend``."""
    if settings.planner == IN_PROCESS:
        if backend is None:
            raise ValueError("the in-process planner needs a simulation backend")
        return InProcessPlanner(backend, settings.preset, settings.tuning.overrides())
    if settings.tuning.overrides():
        log.warning("tuning %s ignored: the REST service plans with its own configuration", settings.tuning.overrides())
    token = settings.api_token.get_secret_value() if settings.api_token else None
    return RestPlanner(settings.planner, token, settings.http_timeout_s)


# ---------------------------------------------------------------- the bridge


@dataclass
class Freshness:
    """The last accepted (seq, stamp) of the perception stream; see bridge_wire."""

    seq: int | None = None
    stamp: float | None = None

    def stale(self, seq: int, stamp: float) -> ErrorItem | None:
        """Why (seq, stamp) is stale, or None."""
        if self.seq is None:
            return None
        if stamp < self.stamp:
            return ErrorItem(type="stale", loc=["stamp"], msg=f"stamp {stamp!r} is older than the last accepted {self.stamp!r}")
        if seq == 0 and stamp == self.stamp:
            return ErrorItem(type="stale", loc=["stamp"], msg=f"a new stream (seq 0) needs a stamp newer than {self.stamp!r}")
        if seq != 0 and seq <= self.seq:
            return ErrorItem(type="stale", loc=["seq"], msg=f"seq {seq} is not above the last accepted {self.seq}")
        return None

    def accept(self, seq: int, stamp: float) -> None:
        self.seq, self.stamp = seq, stamp


class _Latest:
    """A one-place mailbox: ``put`` replaces what waits; ``take`` blocks until something
    arrives or the box is closed (then None)."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._item: PerceptionState | None = None
        self._closed = False

    def put(self, item: PerceptionState | None) -> None:
        with self._cond:
            self._item = item
            self._cond.notify()

    def take(self) -> PerceptionState | None:
        with self._cond:
            while self._item is None and not self._closed:
                self._cond.wait()
            item, self._item = self._item, None
            return None if self._closed else item

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()


class Bridge:
    """The bridge of one table on ``session`` (the caller owns and closes the session).
    ``start()`` declares everything, ``close()`` undeclares it and stops the threads."""

    def __init__(
        self, session: Any, keys: Keys, planner: Planner, options: s.PlanOptions,
        robot_player: int = 0, preset: str = DEFAULT_PRESET, max_queries: int = 2,
    ) -> None:
        self.session = session
        self.keys = keys
        self.planner = planner
        self.options = options
        self.robot_player = robot_player
        self.preset = preset
        self._fresh = Freshness()
        self._lock = threading.Lock()
        self._latest_msg: PerceptionState | None = None  # the last accepted perception message
        self._answered: tuple[s.GameStateIn, s.PlanResponse] | None = None  # last state and its plan
        self._turns = _Latest()
        self._queries = threading.BoundedSemaphore(max_queries)
        self._pool = ThreadPoolExecutor(max_workers=max_queries, thread_name_prefix="bridge-query")
        self._counter_lock = threading.Lock()
        self._events = 0
        self._commands = 0
        self._declared: list[Any] = []
        self._worker = threading.Thread(target=self._turn_worker, name="bridge-turns", daemon=True)

    def start(self) -> Bridge:
        self._events_pub = self.session.declare_publisher(self.keys.events)
        self._stroke_pub = self.session.declare_publisher(self.keys.stroke)
        self._declared = [
            self._events_pub, self._stroke_pub,
            self.session.declare_subscriber(self.keys.state, self.on_state),
            self.session.declare_queryable(self.keys.plan, self.on_plan_query),
        ]
        self._worker.start()
        self.emit("started", f"bridge for table {self.keys.table_id!r}: robot is player {self.robot_player}, "
                             f"planner {getattr(self.planner, 'name', type(self.planner).__name__)}")
        return self

    def close(self, grace_s: float = 10.0) -> None:
        """Stop taking work, wait up to ``grace_s`` for a running plan, undeclare."""
        self._turns.close()
        self._worker.join(grace_s)
        self._pool.shutdown(wait=False, cancel_futures=True)
        self.emit("stopped", "bridge stopping")
        for entity in reversed(self._declared):
            entity.undeclare()
        self._declared = []

    # ------------------------------------------------------------ events

    def emit(self, kind: str, message: str, **fields: Any) -> None:
        """Publish a BridgeEvent (and log it)."""
        with self._counter_lock:
            seq, self._events = self._events, self._events + 1
        event = BridgeEvent(seq=seq, stamp=time.time(), table_id=self.keys.table_id, kind=kind, message=message, **fields)
        level = logging.WARNING if kind in ("state_rejected", "plan_failed", "query_rejected", "query_failed") else logging.INFO
        log.log(level, "%s: %s%s", kind, message, "".join(f"\n  {'.'.join(map(str, e.loc))}: {e.msg}" for e in event.errors))
        self._events_pub.put(encode(event))

    # ------------------------------------------------------------ perception → actuation

    def on_state(self, sample: Any) -> None:
        """Subscriber callback: decode, check, accept; the robot's turns go to the worker."""
        try:
            msg = decode(PerceptionState, sample.payload.to_bytes())
        except MessageError as err:
            self.emit("state_rejected", f"{err.reason} state message rejected", errors=err.errors)
            return
        with self._lock:
            why = self._fresh.stale(msg.seq, msg.stamp)
            if why is None and msg.state is not None:
                why = self._domain_error(msg.state)
            if why is not None:
                self.emit("state_rejected", f"{why.type} state message {msg.seq} rejected", state_seq=msg.seq, errors=[why])
                return
            self._fresh.accept(msg.seq, msg.stamp)
            self._latest_msg = msg
        if msg.over is not None:
            self._turns.put(None)
            result = "a draw" if msg.over.draw else f"player {msg.over.winner} won"
            self.emit("game_over", f"game over after {msg.over.strokes} strokes: {result}", state_seq=msg.seq)
        elif msg.state.to_move != self.robot_player:
            self._turns.put(None)
            self.emit("state_accepted", f"player {msg.state.to_move} (the human) to move: nothing to plan", state_seq=msg.seq)
        else:
            self.emit("state_accepted", f"player {msg.state.to_move} (the robot) to move: planning", state_seq=msg.seq)
            self._turns.put(msg)

    def _domain_error(self, state: s.GameStateIn) -> ErrorItem | None:
        try:
            s.game_input_from(state, self.preset)
        except s.FieldError as err:
            return ErrorItem(type="value_error", loc=list(err.loc), msg=err.msg)
        return None

    def _turn_worker(self) -> None:
        while (msg := self._turns.take()) is not None:
            try:
                self.play_turn(msg)
            except Exception as err:  # the bridge keeps running whatever one turn does
                log.exception("turn %s failed", msg.seq)
                self.emit("plan_failed", f"turn {msg.seq}: {type(err).__name__}: {err}", state_seq=msg.seq,
                          errors=[ErrorItem(type="internal", msg=str(err))])

    def play_turn(self, msg: PerceptionState) -> None:
        """Plan the robot's stroke for ``msg`` and publish it, unless superseded."""
        started = time.perf_counter()
        cached = self._answered
        if cached is not None and cached[0] == msg.state:
            response, note = cached[1], " (the same state as before: the same plan)"
        else:
            request = s.PlanRequest(table_id=self.keys.table_id, state=msg.state, options=self.options)
            try:
                response = self.planner(request)
            except PlanFailed as err:
                self.emit("plan_failed", f"no plan for state {msg.seq}: {err.reason}", state_seq=msg.seq, errors=err.errors)
                return
            note = ""
        seconds = time.perf_counter() - started
        with self._lock:
            if self._latest_msg is not msg:
                self.emit("plan_superseded", f"state {msg.seq} was superseded while planning: stroke dropped",
                          state_seq=msg.seq, plan_id=response.plan_id, seconds=seconds)
                return
            self._answered = (msg.state, response)
            with self._counter_lock:
                seq, self._commands = self._commands, self._commands + 1
            command = StrokeCommand(seq=seq, stamp=time.time(), table_id=self.keys.table_id, state_seq=msg.seq, plan=response)
            self._stroke_pub.put(encode(command))
        what = "no reachable stroke (foul)" if response.foul else f"{response.kind} stroke"
        self.emit("stroke_published", f"command {seq} for state {msg.seq}: {what}{note}", state_seq=msg.seq,
                  plan_id=response.plan_id, seconds=seconds)

    # ------------------------------------------------------------ plan queries

    def on_plan_query(self, query: Any) -> None:
        """Queryable callback: hand the query to the pool, or refuse it at once when busy."""
        if not self._queries.acquire(blocking=False):
            with query:
                self._reply_error(query, [ErrorItem(type="busy", msg="every plan slot of the bridge is busy: retry later")])
            self.emit("query_rejected", "plan query refused: busy")
            return
        try:
            self._pool.submit(self._answer_query, query)
        except RuntimeError:  # shutting down
            self._queries.release()
            with query:
                self._reply_error(query, [ErrorItem(type="busy", msg="the bridge is stopping")])

    def _answer_query(self, query: Any) -> None:
        try:
            with query:
                self.answer_query(query)
        finally:
            self._queries.release()

    def answer_query(self, query: Any) -> None:
        """Decode the PlanRequest, plan, reply the PlanResponse (or an ErrorOut)."""
        started = time.perf_counter()
        try:
            response = self.planner(self.plan_request(query))
        except PlanFailed as err:
            self._reply_error(query, err.errors)
            kind = "query_rejected" if err.reason == "invalid" else "query_failed"
            self.emit(kind, f"plan query not answered: {err.reason}", errors=err.errors)
            return
        except Exception as err:
            log.exception("plan query failed")
            errors = [ErrorItem(type="internal", msg=f"{type(err).__name__}: {err}")]
            self._reply_error(query, errors)
            self.emit("query_failed", "plan query failed", errors=errors)
            return
        query.reply(self.keys.plan, encode(response))
        self.emit("query_answered", f"plan {response.plan_id}: {response.kind} stroke", plan_id=response.plan_id,
                  seconds=time.perf_counter() - started)

    def plan_request(self, query: Any) -> s.PlanRequest:
        """The query's PlanRequest, for this bridge's table (the default when it names
        none); PlanFailed ``invalid`` otherwise."""
        payload = query.payload.to_bytes() if query.payload is not None else b""
        try:
            request = decode(s.PlanRequest, payload)
        except MessageError as err:
            raise PlanFailed("invalid", err.errors) from None
        if "table_id" not in request.model_fields_set:
            return request.model_copy(update={"table_id": self.keys.table_id})
        if request.table_id != self.keys.table_id:
            raise PlanFailed("invalid", [ErrorItem(
                type="value_error", loc=["table_id"],
                msg=f"this bridge plans for table {self.keys.table_id!r}, not {request.table_id!r}")])
        return request

    def _reply_error(self, query: Any, errors: list[ErrorItem]) -> None:
        query.reply_err(encode(ErrorOut(detail=errors)))


def serve_bridge(
    settings: BridgeSettings, session: Any, planner: Planner, stop: threading.Event, grace_s: float = 10.0
) -> None:
    """Run a bridge on ``session`` until ``stop`` is set; the caller owns the session."""
    bridge = Bridge(session, Keys.of(settings.table), planner, settings.options, settings.robot_player,
                    settings.preset, settings.max_queries).start()
    try:
        while not stop.wait(0.5):
            pass
    finally:
        bridge.close(grace_s)
