"""Motion planning of the arms: IK, MuJoCo collision checks, joint-space RRT*, tracking poses."""
