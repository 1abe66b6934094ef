"""A small TOML writer for nested dicts of numbers, strings, bools and lists (the standard
library reads TOML, ``tomllib``, but does not write it). Floats are written with ``repr``, which
round-trips exactly."""

from __future__ import annotations

import math
from numbers import Integral, Real

from inertial_dr.core.errors import ConfigurationError


def _key(k: str) -> str:
    bare = k and all(c.isascii() and (c.isalnum() or c in "_-") for c in k)  # TOML's bare keys are ASCII
    return k if bare else '"' + _escape(k) + '"'


_SHORT_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _escape(s: str) -> str:
    """``s`` for a TOML basic string: quotes and backslashes escaped, and every control character
    (which TOML forbids raw) as a short or ``\\uXXXX`` escape."""
    if any("\ud800" <= c <= "\udfff" for c in s):
        raise ConfigurationError(f"cannot write {s!r:.80} to TOML: it holds a lone surrogate (not Unicode text)")
    return "".join(_SHORT_ESCAPES.get(c) or (f"\\u{ord(c):04x}" if c < " " or c == "\x7f" else c) for c in s)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, Integral):
        return str(int(v))
    if isinstance(v, Real):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return '"' + _escape(v) + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items() if x is not None) + "}"
    raise ConfigurationError(f"cannot write {type(v).__name__} {v!r} to TOML")


def dumps(data: dict) -> str:
    """``data`` as TOML text: scalars and lists at each level first, then one table per dict.

    Parameters
    ----------
    data : dict
        Nested dicts with str keys of bools, ints, floats (nan and inf included), strs and
        lists or tuples of these; None values are left out.

    Returns
    -------
    str
        The TOML document, ending with a newline; ``tomllib.loads`` reads it back exactly.

    Raises
    ------
    ConfigurationError
        A value of another type.
    """

    def table(d: dict, path: list[str]) -> list[str]:
        lines = [f"{_key(k)} = {_value(v)}" for k, v in d.items() if v is not None and not isinstance(v, dict)]
        out = ([f"[{'.'.join(map(_key, path))}]"] if path and (lines or not d) else []) + lines
        for k, v in d.items():
            if isinstance(v, dict):
                out += ([""] if out else []) + table(v, path + [k])
        return out

    return "\n".join(table(data, [])) + "\n"
