"""Keeping the fixtures behind (an addition beyond the paper, ``reseat``): look, route again.

A clip holds the cable across its slot but lets it slide along, and a pull at an angle can
draw a seated cable back out between the lips: the follower's release, or the leader's carry
to the next fixture (most after a handover's pick up, which draws the cable through the clips
behind). The router would go on believing the fixture clipped. With ``reseat``, once the
leader has carried the head to the next fixture (the follower is away from the clips behind
after its release), a look checks every fixture believed clipped behind it: a
successful look whose S_t does not cross that clip's middle plane inside its slot behind the
lips (it lies in front of the mouth, on top of the clip, or away from it) un-believes the
fixture, and the router routes it again before it goes on. A carried estimate is never used
for this: it runs through the believed supports by construction. Each fixture is routed
again at most once, which bounds the run.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from core.tasks.routing.task_planner import SeenOutOfSeat

if TYPE_CHECKING:
    from core.tasks.routing.router import Router


def check_behind(router: Router, index: int) -> None:
    """Look at the fixtures believed clipped before ``index``; raise on one seen out.

    Raises:
        SeenOutOfSeat: A successful look shows the perceived S_t (never the simulator's
            cable) out of the seat of fixture ``SeenOutOfSeat.index`` (the first along the
            route), which is no longer believed clipped.
    """
    if not router.params.features.reseat:
        return
    state = router.state
    behind = [k for k, f in enumerate(router.route_fixtures[:index])
              if f.id in state.believed and f.id not in state.reseated]
    if not behind:
        return
    shape, failure = router.look()
    if failure is not None:
        return
    for k in behind:
        if not router.clips[k].centreline_in_seat(shape):
            fixture = router.route_fixtures[k].id
            router.state = dataclasses.replace(
                state, believed=state.believed - {fixture}, reseated=state.reseated | {fixture})
            router.event("unseated", f"{fixture}: S_t runs out of the clip's seat; it is "
                                     f"routed again before {router.route_fixtures[index].id}")
            raise SeenOutOfSeat(k)
