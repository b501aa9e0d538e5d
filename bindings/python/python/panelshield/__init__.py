"""PanelShield from Python: verify, explain and repair plans for robots that
operate industrial control panels.

>>> import panelshield as ps
>>> panel = ps.Panel.builtin("vfd")
>>> shield = ps.Shield(panel)
>>> report = shield.verify(plan_steps, "cold_start")     # doctest: +SKIP
>>> report.safe, report.counterexample["rule"]           # doctest: +SKIP

Everything JSON-shaped (steps, snapshots, Ω, audit records) is plain dicts
and lists; result objects (Report, Violation, Outcome, ...) are read-only
with ``to_dict()`` / ``to_json()``. Bad input raises a subclass of
``PanelShieldError`` (itself a ``ValueError``); findings (violations) are
results, not exceptions.
"""

from ._native import (
    Diagnostic,
    GoalError,
    LtlError,
    Outcome,
    Panel,
    PanelShieldError,
    Plan,
    PlanError,
    PlannerError,
    PlanRequest,
    Report,
    RobotError,
    Shield,
    Snapshot,
    SnapshotError,
    SpecError,
    TraceError,
    Violation,
    __version__,
    ground,
    repair,
)
from . import ltl, robot

__all__ = [
    "Diagnostic",
    "GoalError",
    "LtlError",
    "Outcome",
    "Panel",
    "PanelShieldError",
    "Plan",
    "PlanError",
    "PlanRequest",
    "PlannerError",
    "Report",
    "RobotError",
    "Shield",
    "Snapshot",
    "SnapshotError",
    "SpecError",
    "TraceError",
    "Violation",
    "__version__",
    "ground",
    "ltl",
    "repair",
    "robot",
]
