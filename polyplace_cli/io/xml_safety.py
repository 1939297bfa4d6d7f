"""Refuse SVG/XML that could expand without bound or reach outside the file.

Python's expat already limits entity amplification; on top of that, before
any parser sees the bytes: no external entities (SYSTEM/PUBLIC), no
parameter entities, no entity whose value refers to another entity (the
billion-laughs shape), at most a few dozen simple text entities (which
Illustrator uses for namespace names), and a size ceiling. After parsing,
before svgelements walks the tree: a depth limit, a bound on what ``<use>``
references expand to, and no non-finite transform.
"""

from __future__ import annotations

import re

from ..errors import InputError

__all__ = ["check_xml", "check_tree", "MAX_BYTES", "MAX_ENTITIES", "MAX_DEPTH", "MAX_ELEMENTS"]

MAX_BYTES = 64 * 1024 * 1024
MAX_ENTITIES = 64

_ENTITY = re.compile(rb"<!ENTITY\s+(%\s+)?([^\s>]+)\s+(SYSTEM|PUBLIC|\"[^\"]*\"|'[^']*')", re.DOTALL)


def check_xml(raw: bytes, where: str) -> None:
    """Raise InputError naming ``where`` when ``raw`` is not safe to parse."""
    if len(raw) > MAX_BYTES:
        raise InputError(f"{where}: {len(raw)} bytes is more than the {MAX_BYTES} an SVG may have here")
    if b"<!ENTITY" not in raw:
        return
    found = _ENTITY.findall(raw)
    if len(found) != raw.count(b"<!ENTITY"):
        raise InputError(f"{where}: an <!ENTITY> declaration polyplace cannot check; refused")
    if len(found) > MAX_ENTITIES:
        raise InputError(f"{where}: {len(found)} XML entities declared (at most {MAX_ENTITIES}); refused")
    for param, name, value in found:
        n = name.decode("utf-8", "replace")
        if param:
            raise InputError(f"{where}: parameter entity %{n} declared; refused")
        if value in (b"SYSTEM", b"PUBLIC"):
            raise InputError(f"{where}: external entity &{n}; refers outside the file; refused (never fetched)")
        if b"&" in value or b"%" in value:
            raise InputError(f"{where}: entity &{n}; expands other entities (an entity-expansion bomb?); refused")


#: deeper element nesting is refused (the readers walk the tree recursively)
MAX_DEPTH = 256
#: more elements than this once every <use> is expanded are refused
MAX_ELEMENTS = 1_000_000
_HREF = ("{http://www.w3.org/1999/xlink}href", "href")
_TRANSFORMS = ("transform", "gradientTransform", "patternTransform")


def check_tree(root, where: str) -> None:
    """Refuse trees too deep to walk, <use> chains that expand without bound, non-finite transforms."""
    stack = [(root, 1)]
    ids = {}
    while stack:
        el, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise InputError(f"{where}: elements nested more than {MAX_DEPTH} deep; refused")
        i = el.get("id")
        if i:
            ids[i] = el
        for name in _TRANSFORMS:
            t = el.get(name)
            if t and re.search(r"nan|inf", t, re.IGNORECASE):
                tag = _local(el.tag)
                raise InputError(f"{where}: <{tag}{f' id={i!r}' if i else ''}> {name}={t!r} is not finite")
        stack.extend((ch, depth + 1) for ch in el)
    memo: dict[int, int] = {}

    def size(el, depth: int, trail: frozenset) -> int:
        key = id(el)
        if key in memo:
            return memo[key]
        if depth > MAX_DEPTH:
            raise InputError(f"{where}: <use> references nested more than {MAX_DEPTH} deep; refused")
        n = 1
        for ch in el:
            n += size(ch, depth + 1, trail)
        if _local(el.tag) == "use":
            ref = next((el.get(h) for h in _HREF if el.get(h)), "")
            target = ids.get(ref[1:]) if ref.startswith("#") else None
            if target is not None:
                if id(target) in trail:
                    raise InputError(f"{where}: <use> {ref!r} refers to itself through its own content; refused")
                n += size(target, depth + 1, trail | {key, id(target)})
        if n > MAX_ELEMENTS:
            raise InputError(f"{where}: more than {MAX_ELEMENTS} elements once <use> references are expanded; "
                             f"refused")
        memo[key] = n
        return n

    size(root, 1, frozenset())


def _local(tag) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""
