"""A base for objects that hold views of arrays they own, rebound after a deep copy."""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod


class HeldViews(ABC):
    """Holds views into its own arrays (MjData's, Pinocchio's) for per-tick reads.

    A deep copy copies the arrays, but a copied view would still look at the original's
    memory; :meth:`__deepcopy__` copies every attribute and then calls :meth:`_bind_views` on
    the copy, so its views look at its own arrays.
    """

    @abstractmethod
    def _bind_views(self) -> None:
        """Take the views from the object's own arrays (called at construction and on copy)."""

    def __deepcopy__(self, memo: dict) -> HeldViews:
        """An independent copy whose views look at its own copies of the data."""
        out = object.__new__(type(self))
        memo[id(self)] = out
        for key, value in self.__dict__.items():
            out.__dict__[key] = copy.deepcopy(value, memo)
        out._bind_views()
        return out
