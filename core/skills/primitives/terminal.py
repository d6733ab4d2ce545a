"""The terminal nodes Success and Error: the skill ends, both arms hold without force."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core.skills.primitives.hold import Hold


@dataclass(frozen=True)
class Success(Hold):
    """The cable is seated: stop moving and stop applying force (paper, Fig. fix skill (d))."""

    name: str = "success"
    terminal: ClassVar[bool] = True
    succeeded: ClassVar[bool] = True


@dataclass(frozen=True)
class Error(Hold):
    """A force or time limit was exceeded: stop moving and stop applying force."""

    name: str = "error"
    terminal: ClassVar[bool] = True
    succeeded: ClassVar[bool] = False
