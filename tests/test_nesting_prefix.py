"""The shared-storage sequence of the layout snapshots (nesting/prefix.py)."""

from __future__ import annotations

import pytest

from polyplace_cli.nesting.prefix import Prefix


def test_a_chain_of_extensions_shares_one_list_and_every_view_keeps_its_items():
    views = [Prefix()]
    for i in range(2000):
        views.append(views[-1].plus(i))
    # one list for all 2,001 snapshots: n references, not n^2 / 2
    assert len({id(v._items) for v in views}) == 1
    for n in (0, 1, 999, 2000):
        assert list(views[n]) == list(range(n))
        assert len(views[n]) == n


def test_extending_an_earlier_view_branches_without_touching_the_later_ones():
    a = Prefix([1, 2, 3])
    b = a.plus(4)
    c = a.plus(40)  # a is no longer the longest prefix of its list: c gets its own
    assert b.tuple() == (1, 2, 3, 4)
    assert c.tuple() == (1, 2, 3, 40)
    assert c._items is not b._items
    assert a.tuple() == (1, 2, 3)
    assert b.plus(5)._items is b._items  # b is its list's longest prefix again


def test_it_reads_like_a_tuple():
    p = Prefix("abc").plus("d")
    q = Prefix("abc").plus("d")
    assert p[0] == "a" and p[-1] == "d" and p[1:3] == ("b", "c")
    assert p.tuple() == q.tuple() == ("a", "b", "c", "d")
    assert bool(Prefix()) is False and bool(p) is True
    with pytest.raises(IndexError):
        p[4]
    with pytest.raises(IndexError):
        p[-5]
    short = Prefix("abcd")
    short.plus("e")
    view = Prefix._view(short._items, 2)
    assert view[-1] == "b" and list(view) == ["a", "b"]
    with pytest.raises(IndexError):
        view[2]
