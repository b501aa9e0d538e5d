"""UR3 / UR3e kinematics. Poses are the flange (``tool0``) in the base frame:
``[x, y, z, rx, ry, rz]`` in metres and a rotation vector in radians, or the
dict ``fk`` returns; joints are six angles in radians, base first."""

from ._native import IkResult, RobotError, fk, ik

__all__ = ["IkResult", "RobotError", "fk", "ik"]
