"""The bridge of one table: perception in, stroke commands and plan answers out, over Zenoh
(``robopool bridge``, GitHub issue 6).  Keys and messages: ``services.bridge.wire``.

One ``Bridge`` owns the declarations of one table on one Zenoh session (STYLE principle 10):

- subscriber on the perception key: ``on_state`` decodes the camera's message, rejects it
  when malformed, invalid (the REST API's checks: ``services.convert.game_from_wire``) or
  stale, and otherwise, when the robot is to move, hands the state to the turn worker;
- the turn worker plans one state at a time, newest first (a state that arrives while a
  plan runs replaces the waiting one; a plan whose state was superseded is dropped), and
  publishes the ``StrokeCommand`` on the actuation key.  The same state seen again (the
  camera repeats itself) gets the same command again without a new plan;
- subscriber on the observation key: ``on_observation`` records each human stroke the
  camera saw for the bridge's opponent (``options.opponent_id``) with the planner client's
  ``record`` (REST: the service stores it; in-process: the client's online model), so the
  next plans use the opponent's updated model;
- queryable on the plan key: ``on_plan_query`` plans the ``PlanRequest`` in the query on a
  small pool (at most ``max_queries`` at once; beyond that an immediate ``busy`` error reply);
- every decision and error is published on the events key; the bridge keeps running.

Planning happens in a ``PlannerClient`` (``services.bridge.clients``): in-process or on
the REST service.
"""

from __future__ import annotations

import logging
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from physics import DEFAULT_PRESET
from services import schemas as s
from services.bridge.clients import PlanFailed, PlannerClient, field_error_item
from services.bridge.mailbox import Freshness, Latest
from services.bridge.wire import (
    BridgeError,
    BridgeErrorsOut,
    BridgeEvent,
    Keys,
    MessageError,
    PerceptionState,
    StrokeCommand,
    decode,
    encode,
)
from services.convert import game_from_wire
from services.settings import BridgeSettings

log = logging.getLogger("robopool.bridge")
WARNINGS = ("state_rejected", "plan_failed", "query_rejected", "query_failed", "observation_rejected")


UNDECLARE_TRIES, UNDECLARE_WAIT_S = 50, 0.02


def _undeclare(entity: Any) -> None:
    """Undeclare a Zenoh entity; one still in use by another thread (a callback running, a
    put under way: Zenoh's Python objects answer "Already borrowed") is tried again for
    about a second, then left to the session's close with a warning."""
    for attempt in range(UNDECLARE_TRIES):
        try:
            entity.undeclare()
            return
        except RuntimeError as err:
            if attempt == UNDECLARE_TRIES - 1:
                log.warning("could not undeclare %s (%s): the session's close drops it", type(entity).__name__, err)
                return
            time.sleep(UNDECLARE_WAIT_S)


class Bridge:
    """The bridge of one table on ``session`` (the caller owns and closes the session).
    ``start()`` declares everything, ``close()`` undeclares it and stops the threads."""

    def __init__(
        self, session: Any, keys: Keys, planner: PlannerClient, options: s.PlanOptions,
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
        self._answered: tuple[s.GameStateIn, s.PlanOut] | None = None  # last state and its plan
        self._turns = Latest()
        self._queries = threading.BoundedSemaphore(max_queries)
        self._pool = ThreadPoolExecutor(max_workers=max_queries, thread_name_prefix="bridge-query")
        self._counter_lock = threading.Lock()
        self._closed = False
        self._muted = False  # set by close(): events are logged only, never put on an undeclared publisher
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
            self.session.declare_subscriber(self.keys.observation, self.on_observation),
            self.session.declare_queryable(self.keys.plan, self.on_plan_query),
        ]
        self._worker.start()
        self.emit("started", f"bridge for table {self.keys.table_id!r}: robot is player {self.robot_player}, "
                             f"planner {getattr(self.planner, 'name', type(self.planner).__name__)}")
        return self

    def close(self, grace_s: float = 10.0) -> None:
        """Stop taking work, wait up to ``grace_s`` for a running plan, undeclare (once: a
        second close does nothing).  Events of callbacks still running are logged only."""
        if self._closed:
            return
        self._closed = True
        self._turns.close()
        self._worker.join(grace_s)
        self._pool.shutdown(wait=False, cancel_futures=True)
        self.emit("stopped", "bridge stopping")
        with self._counter_lock:  # no event put is under way from here on
            self._muted = True
        for entity in reversed(self._declared):
            _undeclare(entity)
        self._declared = []

    # ------------------------------------------------------------ events

    def emit(self, kind: str, message: str, **fields: Any) -> None:
        """Publish a BridgeEvent (and log it)."""
        with self._counter_lock:
            seq, self._events = self._events, self._events + 1
            event = BridgeEvent(seq=seq, stamp=time.time(), table_id=self.keys.table_id, kind=kind, message=message,
                                **fields)
            level = logging.WARNING if kind in WARNINGS else logging.INFO
            log.log(level, "%s: %s%s", kind, message,
                    "".join(f"\n  {'.'.join(map(str, e.loc))}: {e.msg}" for e in event.errors))
            if not self._muted:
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

    def on_observation(self, sample: Any) -> None:
        """Subscriber callback: decode a human stroke and record it for the opponent."""
        try:
            obs = decode(s.ObservationIn, sample.payload.to_bytes())
        except MessageError as err:
            self.emit("observation_rejected", f"{err.reason} observation rejected", errors=err.errors)
            return
        opponent, record = self.options.opponent_id, getattr(self.planner, "record", None)
        if opponent is None or record is None:
            self.emit("observation_ignored", f"observation {obs.observation_id}: no opponent_id to record it for")
            return
        try:
            record(opponent, obs)
        except PlanFailed as err:
            self.emit("observation_rejected", f"observation {obs.observation_id} not recorded: {err.reason}",
                      errors=err.errors)
            return
        self.emit("observation_recorded", f"observation {obs.observation_id} recorded for opponent {opponent!r}")

    def _domain_error(self, state: s.GameStateIn) -> BridgeError | None:
        try:
            game_from_wire(state, self.preset)
        except s.FieldError as err:
            return field_error_item(err)
        return None

    def _turn_worker(self) -> None:
        while (msg := self._turns.take()) is not None:
            try:
                self.play_turn(msg)
            except Exception as err:  # the bridge keeps running whatever one turn does
                log.exception("turn %s failed", msg.seq)
                self.emit("plan_failed", f"turn {msg.seq}: {type(err).__name__}: {err}", state_seq=msg.seq,
                          errors=[BridgeError(type="internal", msg=str(err))])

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
                self._reply_error(query, [BridgeError(type="busy", msg="every plan slot of the bridge is busy: retry later")])
            self.emit("query_rejected", "plan query refused: busy")
            return
        try:
            self._pool.submit(self._answer_query, query)
        except RuntimeError:  # shutting down
            self._queries.release()
            with query:
                self._reply_error(query, [BridgeError(type="busy", msg="the bridge is stopping")])

    def _answer_query(self, query: Any) -> None:
        try:
            with query:
                self.answer_query(query)
        finally:
            self._queries.release()

    def answer_query(self, query: Any) -> None:
        """Decode the PlanRequest, plan, reply the PlanOut (or an BridgeErrorsOut)."""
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
            errors = [BridgeError(type="internal", msg=f"{type(err).__name__}: {err}")]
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
            raise PlanFailed("invalid", [BridgeError(
                type="value_error", loc=["table_id"],
                msg=f"this bridge plans for table {self.keys.table_id!r}, not {request.table_id!r}")])
        return request

    def _reply_error(self, query: Any, errors: list[BridgeError]) -> None:
        query.reply_err(encode(BridgeErrorsOut(detail=errors)))


def serve_bridge(
    settings: BridgeSettings, session: Any, planner: PlannerClient, stop: threading.Event, grace_s: float = 10.0
) -> None:
    """Run a bridge on ``session`` until ``stop`` is set; the caller owns the session."""
    bridge = Bridge(session, Keys.of(settings.table_id), planner, settings.options, settings.robot_player,
                    settings.preset, settings.max_queries).start()
    try:
        while not stop.wait(0.5):
            pass
    finally:
        bridge.close(grace_s)
