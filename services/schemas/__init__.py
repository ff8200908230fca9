"""Wire schemas of the REST API and the Zenoh bridge, one module per resource (STYLE
principle 8: pydantic only on the wire); the converters to and from the domain types are
``services.convert``.

- ``common``: the strict base ``Wire``, ``FieldError``, ids, enumerations derived from
  their source (groups, opponent and kinematic modes, presets), the readiness answer;
- ``state``: a game in progress (``GameStateIn``, balls ``{"id", "x", "y"}``) and a stroke;
- ``simulate``: one simulated stroke and a table's geometry;
- ``plans``: plan requests and options, ``SuggestionOut``, ``PlanOut``, plan status;
- ``opponents``: observations and human models.
"""

from services.schemas.common import (
    GROUP_CODES,
    ID_PATTERN,
    N_POCKETS,
    PRESET_NAMES,
    FieldError,
    GroupName,
    KinematicModeName,
    ObjectId,
    OpponentModeName,
    ReadyResponse,
    Wire,
)
from services.schemas.opponents import (
    DifficultyCoeffsWire,
    HumanModelWire,
    ObservationIn,
    ObservationOut,
    OpponentOut,
    Outcome,
    PocketMapWire,
)
from services.schemas.plans import (
    PlanOptions,
    PlanOut,
    PlanRequest,
    PlanStats,
    PlanStatus,
    PlanStatusOut,
    SuggestionKind,
    SuggestionOut,
    SuggestionsOut,
)
from services.schemas.simulate import (
    TRAJECTORY_MAX_SAMPLES,
    BallPath,
    Circle,
    EventOut,
    GeometryResponse,
    Pocketed,
    Segment,
    SimulateRequest,
    SimulateResponse,
    Trajectory,
)
from services.schemas.state import Ball, GameStateIn, StrokeIn, TableIn

__all__ = [
    "GROUP_CODES", "ID_PATTERN", "N_POCKETS", "PRESET_NAMES", "TRAJECTORY_MAX_SAMPLES",
    "Ball", "BallPath", "Circle", "DifficultyCoeffsWire", "EventOut", "FieldError", "GameStateIn",
    "GeometryResponse", "GroupName", "HumanModelWire", "KinematicModeName", "ObjectId", "ObservationIn",
    "ObservationOut", "OpponentModeName", "OpponentOut", "Outcome", "PlanOptions", "PlanOut", "PlanRequest",
    "PlanStats", "PlanStatus", "PlanStatusOut", "PocketMapWire", "Pocketed", "ReadyResponse", "Segment",
    "SimulateRequest", "SimulateResponse", "StrokeIn", "SuggestionKind", "SuggestionOut", "SuggestionsOut",
    "TableIn", "Trajectory", "Wire",
]
