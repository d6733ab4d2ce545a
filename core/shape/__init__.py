"""Desired-shape input: read a shape file into an open curve on the board, in [m].

- :mod:`core.shape.curve`: arc length, uniform resampling, self-intersection, validation.
- :mod:`core.shape.loaders`: ``load_shape`` / ``load_shape_bytes``, dispatching by extension to
  CSV, JSON, :mod:`core.shape.svg` and :mod:`core.shape.raster` (PNG/JPEG drawings).
- :mod:`core.shape.skeleton`: trace a binary stroke mask to its ordered centre line (also used
  for the camera's view of the cable).

Nothing is re-exported here, so importing the light :mod:`core.shape.curve` does not load
OpenCV or scikit-image.
"""
