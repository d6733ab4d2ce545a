"""MuJoCo models of the work cell: cable, clips, scene, and their calibration."""
