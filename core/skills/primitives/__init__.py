"""The manipulation primitives of the clip-fixing skill and its motion-only baseline."""

from core.skills.primitives.establish_contact import EstablishContact
from core.skills.primitives.hold import Hold
from core.skills.primitives.move import Move
from core.skills.primitives.push_in import PushIn
from core.skills.primitives.stretch import Stretch
from core.skills.primitives.terminal import Error, Success

__all__ = ["Error", "EstablishContact", "Hold", "Move", "PushIn", "Stretch", "Success"]
