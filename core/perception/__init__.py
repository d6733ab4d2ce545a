"""Perception of the cable's shape S_t from the overhead camera, without learned weights.

The paper segments the cable with FASTDLO; its learned weights cannot be fetched here, and
non-learning pipelines (mBEST, DLOFTBs) do this task well, so the pipeline is classical.

Modules: :mod:`core.perception.segment` (HSV threshold and morphology),
:mod:`core.perception.camera` (pinhole model of a MuJoCo camera, pixel rays onto the board,
z-depth back-projection), :mod:`core.perception.rgbd` (a simulated RGB-D camera's colour and
depth frame), :mod:`core.perception.depth` (the cable's centre-line height from the depth
image), :mod:`core.perception.cable_tracker` (mask -> ordered path V_t -> board spline, with
measured heights when a depth image is given) and :mod:`core.perception.rig` (a rendered
board-and-cable rig and the error against its truth).
"""
