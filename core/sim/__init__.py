"""The simulated work cell: Panda asset, scene builder, cable, clips, Cell."""
