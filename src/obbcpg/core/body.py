"""What a body the CPG drives is to its FMU and to the reference path: `core.legs.LegModel`
and `core.mujoco_body.MujocoBody` are two (tests/fmi/test_kinds.py holds them to it). Its
kind (fmi.kinds `Kind.body`) names the class; the FMU and the reference path both make it
with `build`, so a body is made one way."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Protocol, runtime_checkable


@runtime_checkable
class Body(Protocol):
    """A body stepped by the CPG's commands (flexor_<leg>, extensor_<leg>, each in [0, 1])."""

    @classmethod
    def build(cls, parameters: Mapping[str, Any], files: Mapping[str, Path], start_time: float) -> Body:
        """The body of an FMU's parameter values (by name), its data files (by manifest key:
        `leg_parameters`, `mjcf`, ...), starting at `start_time` (s)."""

    @property
    def time(self) -> float:
        """Model time (s)."""

    def step(self, t: float, h: float, commands: Mapping[str, float]) -> None:
        """Advance from t (s, the model time) to t + h with the commands held; a bad input is
        refused (ValueError) before anything changes."""

    def outputs(self) -> dict[str, float]:
        """The FMU's outputs by name, of the current state."""

    def get_state(self) -> dict[str, Any]:
        """The whole state, JSON numbers, with its "start_time" (s)."""

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Go back to a state of get_state (ValueError, unchanged, for one that is not)."""
