"""Length units: names, factors, the DXF ``$INSUNITS`` codes, plausibility checks.

Every unit is known by one short name (``mm``, ``cm``, ``m``, ``in``, ``ft``,
…) and its length in millimetres. ``factor(a, b)`` converts lengths in ``a``
to lengths in ``b``.
"""

from __future__ import annotations

from ..errors import UnitsError

__all__ = [
    "MM_PER_UNIT",
    "INSUNITS",
    "INSUNITS_CODE",
    "normalize_units",
    "factor",
    "extent_warning",
]

#: millimetres per unit, by canonical name
MM_PER_UNIT: dict[str, float] = {
    "um": 1e-3,
    "mm": 1.0,
    "cm": 10.0,
    "dm": 100.0,
    "m": 1000.0,
    "km": 1e6,
    "mil": 0.0254,
    "in": 25.4,
    "ft": 304.8,
    "yd": 914.4,
    "pt": 25.4 / 72.0,
    "pc": 25.4 / 6.0,
}

_ALIASES = {
    "micron": "um", "microns": "um", "µm": "um", "micrometer": "um", "micrometers": "um",
    "millimeter": "mm", "millimeters": "mm", "millimetre": "mm", "millimetres": "mm",
    "centimeter": "cm", "centimeters": "cm", "centimetre": "cm", "centimetres": "cm",
    "decimeter": "dm", "decimeters": "dm",
    "meter": "m", "meters": "m", "metre": "m", "metres": "m",
    "kilometer": "km", "kilometers": "km",
    "thou": "mil", "mils": "mil",
    "inch": "in", "inches": "in", '"': "in",
    "foot": "ft", "feet": "ft", "'": "ft",
    "yard": "yd", "yards": "yd",
    "point": "pt", "points": "pt", "pica": "pc", "picas": "pc",
}

#: DXF $INSUNITS code -> canonical unit name (0, unitless, is not here)
INSUNITS: dict[int, str] = {
    1: "in", 2: "ft", 4: "mm", 5: "cm", 6: "m", 7: "km", 9: "mil", 10: "yd",
    13: "um", 14: "dm",
}
#: canonical unit name -> $INSUNITS code
INSUNITS_CODE: dict[str, int] = {v: k for k, v in INSUNITS.items()}
INSUNITS_CODE.update({"pt": 0, "pc": 0})


def normalize_units(name: str) -> str:
    """The canonical name of a unit, or UnitsError naming the accepted ones."""
    s = str(name).strip().lower()
    s = _ALIASES.get(s, s)
    if s not in MM_PER_UNIT:
        raise UnitsError(f"unknown units {name!r}; expected one of {', '.join(MM_PER_UNIT)}")
    return s


def factor(from_units: str, to_units: str) -> float:
    """Multiply a length in ``from_units`` by this to get it in ``to_units``."""
    return MM_PER_UNIT[normalize_units(from_units)] / MM_PER_UNIT[normalize_units(to_units)]


#: units a drawing is plausibly in, tried when its size looks wrong
_LIKELY = ("mm", "cm", "m", "in")


def extent_warning(size: float, units: str) -> str | None:
    """A warning when a drawing of largest side ``size`` (in ``units``) is implausible.

    Plausible is 0.1 mm to 10 m. The warning says what the size would be in
    the other likely units, so the user can pick the right ``--units``.
    """
    if not size > 0:
        return None
    mm = size * MM_PER_UNIT[units]
    if 0.1 <= mm <= 10_000.0:
        return None
    what = "over 10 m" if mm > 10_000.0 else "under 0.1 mm"
    alts = []
    for u in _LIKELY:
        if u == units:
            continue
        alt_mm = size * MM_PER_UNIT[u]
        if 0.1 <= alt_mm <= 10_000.0:
            alts.append(f"{alt_mm:g} mm if drawn in {u}")
    hint = ("; it would be " + ", ".join(alts)) if alts else ""
    return f"the drawing is {size:g} {units} across ({what}){hint}: check the units (--units)"
