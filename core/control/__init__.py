"""Arm control: Pinocchio model, Cartesian impedance, adaptive stiffness, sensing, gripper."""
