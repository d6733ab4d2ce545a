"""Hostile JSON documents made from a valid one, and the faithfulness check of what loaded.

A mutation picks a part of the document (a top-level key, uniformly, so small parts are hit as
often as large ones), then a path inside it, and there replaces the value (by a type
confusion of the original, see :func:`fuzz_support.confused_with`, or any hostile value),
deletes the key, or adds an unknown key beside it; one example in ten is instead JSON nested
up to 120k deep.
"""

from __future__ import annotations

import json
import math
from typing import NamedTuple

from fuzz_support import confused_with, deep_json, hostile_values
from hypothesis import strategies as st


class Mutation(NamedTuple):
    """A hostile document's text and what was done where (``how``: replace, delete, add...)."""

    text: str
    path: tuple | None
    how: str
    value: object


def paths_of(node: object, prefix: tuple = ()) -> list[tuple]:
    """Every path into ``node``; a list of numbers or of points counts as one leaf."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += paths_of(value, (*prefix, key))
    elif isinstance(node, list) and node and not _numeric(node):
        for index, value in enumerate(node[:2]):
            out += paths_of(value, (*prefix, index))
    return out


def _numeric(node: object) -> bool:
    if isinstance(node, list):
        return all(_numeric(v) for v in node)
    return isinstance(node, (int, float)) and not isinstance(node, bool)


def get(node: object, path: tuple) -> object:
    """The value at ``path`` of nested dicts and lists."""
    for key in path:
        node = node[key]
    return node


def mutations(base: dict) -> st.SearchStrategy[Mutation]:
    """Hostile variants of the valid document ``base``."""
    paths = paths_of(base)
    groups = sorted({p[0] for p in paths})

    @st.composite
    def mutate(draw) -> Mutation:
        if draw(st.integers(0, 9)) == 0:
            return Mutation(draw(deep_json()), None, "deep", None)
        doc = json.loads(json.dumps(base))
        group = draw(st.sampled_from(groups))
        path = draw(st.sampled_from([p for p in paths if p[0] == group]))
        parent = get(doc, path[:-1])
        how = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add"]))
        value = draw(confused_with(get(base, path)) | hostile_values())
        if how == "replace":
            parent[path[-1]] = value
        elif how == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(parent, dict):
            how, path = "add", (*path[:-1], "unknown_key")
            parent["unknown_key"] = value
        else:
            how = "noop"
        return Mutation(json.dumps(doc), path, how, value)

    return mutate()


def same(given: object, back: object) -> bool:
    """Whether a value came back as given (numbers to the documents' 1e-9 rounding)."""
    if isinstance(given, bool) or isinstance(back, bool):
        return type(given) is type(back) and given == back
    if isinstance(given, (int, float)) and isinstance(back, (int, float)):
        return math.isclose(given, back, rel_tol=1e-9, abs_tol=1e-9)
    if isinstance(given, list) and isinstance(back, (list, tuple)):
        return len(given) == len(back) and all(same(a, b) for a, b in zip(given, back))
    return type(given) is type(back) and given == back


def check_faithful(base: dict, mutation: Mutation, saved_again: dict, skip: tuple = ()) -> None:
    """What loaded must be what was given: a replaced leaf comes back, an unknown key is refused.

    Args:
        base: The valid document the mutation started from.
        mutation: The mutation that loaded without error.
        saved_again: The loaded value's own document.
        skip: Top-level keys whose values the loader legitimately resolves (file names).
    """
    assert mutation.how != "add", f"unknown key {mutation.path} was dropped, not refused"
    path = mutation.path
    if mutation.how != "replace" or path[0] in skip or isinstance(get(base, path), dict):
        return
    back = get(saved_again, path)
    assert same(mutation.value, back), f"{path}: {mutation.value!r} came back as {back!r}"
