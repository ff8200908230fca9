"""The Zenoh bridge between the robot's processes and the planner (docs/bridge.md).

- ``wire``: the key expressions and JSON messages, and their codec;
- ``clients``: the ``PlannerClient``s (``InProcessPlanner``, ``RestPlanner``) and ``PlanFailed``;
- ``mailbox``: the perception stream's freshness and the turn worker's mailbox;
- ``bridge``: ``Bridge``, one table's declarations on one session, and ``serve_bridge``.

Its settings (``BridgeSettings``, ``ZenohSettings``) live in ``services.settings``.
"""

from services.bridge.bridge import Bridge, serve_bridge
from services.bridge.clients import (
    InProcessPlanner,
    PlanFailed,
    PlannerClient,
    RestPlanner,
    make_planner,
)
from services.bridge.wire import (
    BridgeError,
    BridgeErrorsOut,
    BridgeEvent,
    GameOver,
    Keys,
    MessageError,
    PerceptionState,
    StrokeCommand,
    decode,
    encode,
)
from services.settings import IN_PROCESS, BridgeSettings, PlanTuning, ZenohSettings

__all__ = [
    "IN_PROCESS",
    "Bridge",
    "BridgeError",
    "BridgeErrorsOut",
    "BridgeEvent",
    "BridgeSettings",
    "GameOver",
    "InProcessPlanner",
    "Keys",
    "MessageError",
    "PerceptionState",
    "PlanFailed",
    "PlanTuning",
    "PlannerClient",
    "RestPlanner",
    "StrokeCommand",
    "ZenohSettings",
    "decode",
    "encode",
    "make_planner",
    "serve_bridge",
]
