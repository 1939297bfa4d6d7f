"""Result types of the rotation solver: bounding curves and faces (ALGORITHM.md §5, paper §3.2.3).

- a **bounding curve** of a face is ``ξ = num(θ) / den(θ)``, both cs forms
  (Proposition 4: 0, 1, cs or cs/cs), labelled by the contact it makes a
  double contact with;
- a **face** is a region of ``Φ(C)`` between two bounding curves over an angle
  range, mapped into ``(θ, x, y)`` by ``u(θ, ξ) = U0 + R_θ U1 + ξ (e + R_θ f)``:
  a ruled surface, for each θ the segment from ``u(θ, low(θ))`` to
  ``u(θ, up(θ))``. A face with ``theta_lo == theta_hi`` is an exact fit that
  exists at one angle only (a segment or a point in that plane).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .trig import cs_eval
from .types import Contact

__all__ = ["CurveKind", "Curve", "Face"]


class CurveKind:
    ZERO = "zero"  # ξ = 0: the contact segment's first end
    ONE = "one"  # ξ = 1: its last end
    RATIO = "ratio"  # ξ = num/den: a double contact with another contact


@dataclass(frozen=True, eq=False)
class Curve:
    """``ξ(θ) = num(θ) / den(θ)``, a double contact of the face's contact with ``contact``.

    ``num`` is the exact side (where the other contact holds); the sweep
    decided blocking with the side shrunk by the tolerance (§7).
    """

    kind: str
    num: tuple[float, float, float]
    den: tuple[float, float, float]
    contact: Contact | None
    key: int  # identity within its contact's sweep: -1 zero, -2 one, else 8*pair + 2*q + (σ > 0)

    def value(self, theta):
        d = cs_eval(np.asarray(self.den), theta)
        return cs_eval(np.asarray(self.num), theta) / d

    def to_json(self) -> dict:
        out = {"kind": self.kind, "num": [float(v) for v in self.num], "den": [float(v) for v in self.den]}
        if self.contact is not None:
            out["contact"] = self.contact.to_json()
        return out


@dataclass(eq=False)
class Face:
    """One face of the boundary of the free space in ``(θ, x, y)``."""

    contact: Contact
    theta_lo: float
    theta_hi: float
    low: Curve
    up: Curve
    U0: np.ndarray
    U1: np.ndarray
    e: np.ndarray
    f: np.ndarray
    feasible: bool = True
    index: int = -1
    neighbours: list[int] = field(default_factory=list)
    #: the exact sides of the contact's constraints, ``(P, Q)`` each (K, 4, 3): ξ = −P/Q where a side is met
    sides: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    def breakpoints(self, theta: float) -> np.ndarray:
        """Every ξ in (low, up) at θ where a side of some parallelogram of the contact is met.

        Between two of them nothing about the placed part's relation to nearby
        edges changes; with collinear edges feasibility can change at them
        even though no edge is crossed properly.
        """
        if self.sides is None:
            return np.zeros(0)
        P, Q = self.sides
        cs1 = np.array([math.cos(theta), math.sin(theta), 1.0])
        pv, qv = P @ cs1, Q @ cs1
        nz = np.abs(qv) > 1e-300
        xi = -pv[nz] / qv[nz]
        lo = float(np.clip(self.low.value(theta), 0.0, 1.0))
        hi = float(np.clip(self.up.value(theta), 0.0, 1.0))
        return np.unique(xi[(xi > lo) & (xi < hi)])

    @property
    def is_degenerate(self) -> bool:
        """An exact fit at one angle only."""
        return self.theta_hi <= self.theta_lo

    def position(self, theta, xi):
        theta = np.asarray(theta, dtype=float)
        xi = np.asarray(xi, dtype=float)
        c, s = np.cos(theta), np.sin(theta)
        x = self.U0[0] + c * self.U1[0] - s * self.U1[1] + xi * (self.e[0] + c * self.f[0] - s * self.f[1])
        y = self.U0[1] + s * self.U1[0] + c * self.U1[1] + xi * (self.e[1] + s * self.f[0] + c * self.f[1])
        return np.stack([x, y], axis=-1)

    def _ends(self, theta: float) -> tuple[float, float]:
        lo = float(np.clip(self.low.value(theta), 0.0, 1.0))
        hi = float(np.clip(self.up.value(theta), 0.0, 1.0))
        if lo > hi:  # an exact fit: the two unshrunk sides crossed by less than the tolerance
            lo = hi = 0.5 * (lo + hi)
        return lo, hi

    def segment(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        """The cross-section at ``theta``: the segment of placements, low end first."""
        lo, hi = self._ends(theta)
        return self.position(theta, lo), self.position(theta, hi)

    def end(self, theta: float, side: int) -> np.ndarray:
        """``segment(theta)[side]``, the other end not computed."""
        return self.position(theta, self._ends(theta)[side])

    def contains_angle(self, theta: float, atol: float) -> bool:
        """Is ``theta`` (taken modulo 2π: the same placements) in the face's angle range?"""
        for t in (theta, theta - 2 * math.pi, theta + 2 * math.pi):
            if self.theta_lo - atol <= t <= self.theta_hi + atol:
                return True
        return False

    def to_json(self) -> dict:
        return {
            "contact": self.contact.to_json(),
            "angle_range_deg": [math.degrees(self.theta_lo), math.degrees(self.theta_hi)],
            "low": self.low.to_json(),
            "up": self.up.to_json(),
            # u(θ, ξ) = origin + R(θ)·rotating + ξ·(direction + R(θ)·rotating_direction)
            "placement": {"origin": [float(v) for v in self.U0], "rotating": [float(v) for v in self.U1],
                          "direction": [float(v) for v in self.e], "rotating_direction": [float(v) for v in self.f]},
            "feasible": bool(self.feasible),
        }
