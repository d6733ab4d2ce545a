"""Perception of the cable's shape S_t from the overhead camera, without learned weights.

The paper segments the cable with FASTDLO; its learned weights cannot be fetched here, and
non-learning pipelines (mBEST, DLOFTBs) do this task well, so the pipeline is classical.

Modules: :mod:`core.perception.segment` (HSV threshold and morphology),
:mod:`core.perception.camera` (pinhole model of a MuJoCo camera, pixel rays onto the board),
:mod:`core.perception.cable_tracker` (mask -> ordered path V_t -> board-plane spline) and
:mod:`core.perception.rig` (a rendered board-and-cable rig and the error against its truth).
"""
