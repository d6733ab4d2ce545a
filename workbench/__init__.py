"""The browser workbench (viser): draw, plan, run, replay and save cable-routing sessions."""
