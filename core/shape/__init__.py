"""Desired-shape input: read a shape file into an open curve on the board, in [m].

Modules: :mod:`core.shape.curve` (arc length, resampling, validation), :mod:`core.shape.loaders`
(file formats), :mod:`core.shape.skeleton` (tracing a stroke mask to its centre line).
"""
