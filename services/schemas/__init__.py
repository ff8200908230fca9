"""Wire schemas of the REST API and the Zenoh bridge, one module per resource (STYLE
principle 8: pydantic only on the wire); the converters to and from the domain types are
``services.convert``.

- ``common``: the strict base ``Wire``, ``FieldError``, ids, enumerations derived from
  their source (groups, opponent and kinematic modes, presets), the readiness answer, the
  two error bodies (``ErrorsOut`` for 400 and 422, ``MessageOut`` for the rest);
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
    ErrorItem,
    ErrorsOut,
    FieldError,
    GroupName,
    KinematicModeName,
    MessageOut,
    ObjectId,
    OpponentModeName,
    ReadyResponse,
    Wire,
)
from services.schemas.opponents import (
    DifficultyCoeffsWire,
    HumanModelWire,
    ModelSource,
    ObservationIn,
    ObservationOut,
    OpponentModelOut,
    OpponentOut,
    Outcome,
    PocketMapWire,
    StrokeFeaturesWire,
    WeaknessFoundOut,
    WeaknessWire,
)
from services.schemas.plans import (
    PlanOptions,
    PlanOut,
    PlanRequest,
    PlanStats,
    PlanStatus,
    PlanStatusOut,
    PlanSummaryOut,
    SuggestionKind,
    SuggestionOut,
    SuggestionsOut,
    TableOut,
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
    "Ball", "BallPath", "Circle", "DifficultyCoeffsWire", "ErrorItem", "ErrorsOut", "EventOut", "FieldError", "GameStateIn",
    "GeometryResponse", "GroupName", "HumanModelWire", "KinematicModeName", "MessageOut", "ModelSource", "ObjectId",
    "ObservationIn", "ObservationOut", "OpponentModeName", "OpponentModelOut", "OpponentOut", "Outcome", "PlanOptions",
    "PlanOut", "PlanRequest",
    "PlanStats", "PlanStatus", "PlanStatusOut", "PlanSummaryOut", "PocketMapWire", "Pocketed", "ReadyResponse", "Segment",
    "SimulateRequest", "SimulateResponse", "StrokeFeaturesWire", "StrokeIn", "SuggestionKind", "SuggestionOut", "SuggestionsOut",
    "TableIn", "TableOut", "Trajectory", "WeaknessFoundOut", "WeaknessWire", "Wire",
]
