"""OBB parameters derived from two reversibilities (paper Section II.B, eq. 4-8).

For an edge between neurons a and b with integer reversibilities r_a, r_b >= 1:
r' = 10 ** (decimal digits of max(r_a, r_b)), f = r_a + r_b - gcd(r_a, r_b),
theta_a = r_a / f, theta_b = 1 - theta_a, w_ab = r_a / r', w_ba = r_b / r'.
All values are exact `Fraction`s; callers wanting floats convert once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from numbers import Integral, Real


def check_reversibility(name: str, value: object) -> int:
    """Return `value` as an int if it is a whole number >= 1, else raise ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        if isinstance(value, Real) and not isinstance(value, bool) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} = {value!r}: a reversibility must be a whole number >= 1")
    if value < 1:
        raise ValueError(f"{name} = {value}: a reversibility must be >= 1")
    return int(value)


def as_number(value: object, error: str, **fields: object) -> float:
    """float(value), or ValueError(error.format(value=value, **fields)) when the value is not a
    number (a bool is not one). The message is formatted only then: this runs on hot paths."""
    if not isinstance(value, bool):
        try:
            return float(value)
        except (TypeError, ValueError):
            pass
    raise ValueError(error.format(value=value, **fields))


def check_update_period(value: object, name: str = "update_period") -> float:
    """Return the update period (s) as a float if it is finite and > 0, else raise ValueError."""
    period = as_number(value, "{name} = {value!r}: must be a number of seconds > 0", name=name)
    if not math.isfinite(period) or period <= 0:
        raise ValueError(f"{name} = {value!r}: must be a finite number of seconds > 0")
    return period


def decimal_fraction(name: str, value: object) -> Fraction:
    """Read a start value as the decimal it is written as (0.66 -> 66/100), exactly.

    Floats are read through their shortest repr, so `0.66` means 66/100, not the
    binary double nearest to it. NaN, infinities and non-numbers raise ValueError.
    """
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r}: must be a finite number")
    if isinstance(value, Fraction | Integral):
        return Fraction(value)
    if isinstance(value, str):
        text = value.strip()
    elif isinstance(value, Real):
        text = repr(float(value))
    else:
        raise ValueError(f"{name} = {value!r}: must be a finite number")
    try:
        result = Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise ValueError(f"{name} = {value!r}: must be a finite number") from None
    return result


def r_prime(r_a: int, r_b: int) -> int:
    """The weight scale r' = h(max(r_a, r_b)): 10 to the number of decimal digits (463 -> 1000)."""
    return 10 ** len(str(max(r_a, r_b)))


@dataclass(frozen=True)
class EdgeParams:
    """Exact parameters of one OBB edge a-b (the paper's i-j)."""

    r_a: int
    r_b: int
    r_prime: int
    f: int
    theta_a: Fraction
    theta_b: Fraction
    w_ab: Fraction  #: weight of neuron a, r_a / r' (Table 1)
    w_ba: Fraction  #: weight of neuron b, r_b / r'

    @classmethod
    def derive(cls, r_a: int, r_b: int) -> "EdgeParams":
        """Derive every parameter from the two reversibilities (eq. 4-8)."""
        r_a = check_reversibility("r_i", r_a)
        r_b = check_reversibility("r_j", r_b)
        scale = r_prime(r_a, r_b)
        f = r_a + r_b - math.gcd(r_a, r_b)
        theta_a = Fraction(r_a, f)
        return cls(
            r_a=r_a,
            r_b=r_b,
            r_prime=scale,
            f=f,
            theta_a=theta_a,
            theta_b=1 - theta_a,
            w_ab=Fraction(r_a, scale),
            w_ba=Fraction(r_b, scale),
        )
