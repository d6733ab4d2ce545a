"""The workbench's GUI panels, one per folder: Shape, Fixtures, Execution, Session."""
