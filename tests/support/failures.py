"""Reading the ``failure`` tree of a failed chair in ``report.json``."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any


def nodes(failure: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """Every failure of the tree, depth first (the root first)."""
    yield failure
    for child in failure["children"]:
        yield from nodes(child)


def leaves(failure: dict[str, Any]) -> list[dict[str, Any]]:
    """The failures with nothing beneath them: what stopped each alternative."""
    return [f for f in nodes(failure) if not f["children"]]


def blocking(failure: dict[str, Any]) -> set[str]:
    """Every body named in the way anywhere in the tree."""
    return {b for f in nodes(failure) for b in f["blocking"]}
