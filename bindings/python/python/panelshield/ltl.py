"""LTLf with past operators (flloat / LTLf2DFA syntax): ``check`` a formula
on a finite trace, or feed an online ``Monitor`` one valuation at a time.

A trace step is a list of the atoms true at that step (every other atom is
false) or a dict giving every atom of the formula ``True``, ``False`` or
``None`` (unknown). Atom names are written as in the formula
(``door_open``, ``speed <= 50 Hz``).
"""

from ._native import LtlError, Monitor, TraceError
from ._native import Result
from ._native import check

__all__ = ["LtlError", "Monitor", "Result", "TraceError", "check"]
