"""Clip types: the catalogue (:mod:`core.clips.catalogue`) and the choice of a layout's clip.

:mod:`core.clips.choice` picks the type for the cable's diameter, or the part the user names.
"""
