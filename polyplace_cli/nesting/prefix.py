"""An immutable sequence that shares its storage with the sequences it extends.

The search keeps a snapshot of the layout after every item it places, so
that a new order replays its common prefix for free. With each sheet's parts
in a tuple, the snapshot after the i-th part held a tuple of i parts: a
one-sheet run of n parts held n²/2 references (20,000 discs: 1.6 GB). A
``Prefix`` is a length and a list that only grows: extending the longest
prefix of a list appends to it in place, and the shorter prefixes, which see
only their first ``n`` items, are unchanged; extending a shorter one (a
search move that branches off an earlier snapshot) copies its items into a
new list. Snapshots of one construction then share one list.
"""

from __future__ import annotations

import itertools
from typing import Generic, Iterable, Iterator, TypeVar

__all__ = ["Prefix"]

T = TypeVar("T")


class Prefix(Generic[T]):
    """The first ``n`` items of an append-only list, read-only."""

    __slots__ = ("_items", "_n")

    def __init__(self, items: Iterable[T] = ()) -> None:
        self._items: list[T] = list(items)
        self._n = len(self._items)

    @classmethod
    def _view(cls, items: list[T], n: int) -> "Prefix[T]":
        p = cls.__new__(cls)
        p._items, p._n = items, n
        return p

    def plus(self, item: T) -> "Prefix[T]":
        """This sequence and ``item`` after it (appended in place when no longer one shares the list)."""
        if len(self._items) == self._n:
            self._items.append(item)
            return Prefix._view(self._items, self._n + 1)
        items = self._items[:self._n]
        items.append(item)
        return Prefix._view(items, self._n + 1)

    def tuple(self) -> tuple[T, ...]:
        return tuple(self._items) if len(self._items) == self._n else tuple(self._items[:self._n])

    def __len__(self) -> int:
        return self._n

    def __bool__(self) -> bool:
        return self._n > 0

    def __iter__(self) -> Iterator[T]:
        return itertools.islice(self._items, self._n)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return self.tuple()[i]
        n = self._n
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError("Prefix index out of range")
        return self._items[i]

    def __repr__(self) -> str:
        return f"Prefix({list(self)!r})"
