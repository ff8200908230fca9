"""robopool physics: an event-based pool simulator (SPEC §2).

    from physics import Table, TableState, Stroke, simulate, simulate_batch, rack
"""

from .params import DEFAULT_PARAMS, BallBallModel, CushionModel, Params
from .rack import break_stroke, rack
from .simulate import BatchResult, ShotResult, simulate, simulate_batch
from .state import CUE, EIGHT, SOLIDS, STRIPES, Stroke, TableState, validate_state
from .table import Table

__all__ = [
    "CUE",
    "DEFAULT_PARAMS",
    "EIGHT",
    "SOLIDS",
    "STRIPES",
    "BallBallModel",
    "BatchResult",
    "CushionModel",
    "Params",
    "ShotResult",
    "Stroke",
    "Table",
    "TableState",
    "break_stroke",
    "rack",
    "simulate",
    "simulate_batch",
    "validate_state",
]
