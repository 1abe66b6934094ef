"""Timing on a shared, noisy machine: competitors interleaved in rounds, figures as medians over
rounds, ratios of two things timed in the same rounds."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np


def interleaved(funcs: dict[str, Callable[[], object]], number: int, rounds: int) -> dict[str, np.ndarray]:
    """Seconds per call of every function, per round.

    Within a round each function runs ``number`` times; the order rotates between rounds
    (A B C, B C A, ...) so drift in the machine's speed hits all alike.

    Parameters
    ----------
    funcs : dict of str to callable
        Name → a function of no arguments.
    number : int
        Calls per function per round.
    rounds : int
        Rounds.

    Returns
    -------
    dict of str to ndarray
        Name → seconds per call in each round, shape (rounds,).
    """
    names = list(funcs)
    out = {n: np.empty(rounds) for n in names}
    for r in range(rounds):
        k = r % len(names)
        for name in names[k:] + names[:k]:
            f = funcs[name]
            t0 = time.perf_counter()
            for _ in range(number):
                f()
            out[name][r] = (time.perf_counter() - t0) / number
    return out


def median_ratio(times: dict[str, np.ndarray], a: str, b: str) -> float:
    """Median over rounds of ``t_a / t_b`` (both timed in the same rounds by [`interleaved`][inertial_dr.core.timing.interleaved]).

    Parameters
    ----------
    times : dict
        Name → per-round times (s), from [`interleaved`][inertial_dr.core.timing.interleaved].
    a, b : str
        The numerator's and the denominator's names.

    Returns
    -------
    float
        The median ratio.
    """
    return float(np.median(times[a] / times[b]))


def fastest(times: dict[str, np.ndarray], names: Sequence[str]) -> str:
    """The name among ``names`` with the smallest median time.

    Parameters
    ----------
    times : dict
        Name → per-round times (s), from [`interleaved`][inertial_dr.core.timing.interleaved].
    names : sequence of str
        The candidates.

    Returns
    -------
    str
        The fastest candidate.
    """
    return min(names, key=lambda n: float(np.median(times[n])))


def cycling(f: Callable, items: Sequence[tuple]) -> Callable[[], object]:
    """A no-argument callable that applies ``f`` to the next of ``items`` on each call (cyclically).

    Parameters
    ----------
    f : callable
        Called as ``f(*item)``.
    items : sequence of tuple
        The argument tuples, used in turn.

    Returns
    -------
    callable
        The no-argument wrapper (for [`interleaved`][inertial_dr.core.timing.interleaved]).
    """
    state = [0]
    n = len(items)

    def call():
        j = state[0]
        state[0] = j + 1 if j + 1 < n else 0
        return f(*items[j])

    return call
