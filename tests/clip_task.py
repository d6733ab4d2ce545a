"""The clip task and parameters the skill's synthetic and closed-loop tests share."""

from core.skills import ClipFixingParams, ClipTask

#: A clip at (0.5, 0.2) opening along +y, the cable along +x, on the board.
TASK = ClipTask(entry_world=[0.5, 0.2, 0.03], opening_world=[0, 1, 0], tangent_world=[1, 0, 0])
X, U = TASK.tangent_world, TASK.opening_world
#: The paper's plain thresholds: no hysteresis band, no debounce.
EXACT = ClipFixingParams(debounce_s=0.0, hysteresis_N=0.0)
