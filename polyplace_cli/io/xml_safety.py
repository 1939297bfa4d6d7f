"""Refuse SVG/XML that could expand without bound or reach outside the file.

Python's expat already limits entity amplification; on top of that, before
any parser sees the bytes: no external entities (SYSTEM/PUBLIC), no
parameter entities, no entity whose value refers to another entity (the
billion-laughs shape), at most a few dozen simple text entities (which
Illustrator uses for namespace names), and a size ceiling.
"""

from __future__ import annotations

import re

from ..errors import InputError

__all__ = ["check_xml", "MAX_BYTES", "MAX_ENTITIES"]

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
