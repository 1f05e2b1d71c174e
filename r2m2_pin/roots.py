"""The Illinois root finder (a regula falsi that halves the stale end's value), one update at a
time so that callers integrate their own trial states: the flight loop's events (each trial a
step of the plant) and the impact predictor (each trial a point-mass step) share it.

A bracket (lo, hi) on a step fraction with values glo > 0 >= ghi; ``side`` remembers which end
moved last (-1 lo, +1 hi, 0 neither yet).
"""

from __future__ import annotations

import math

from .jit import kernel


@kernel
def illinois_trial(lo: float, hi: float, glo: float, ghi: float) -> float:
    """The next trial point inside (lo, hi]: the secant's root, or the midpoint when a value
    is not finite or the two are equal."""
    if ghi != glo and math.isfinite(glo) and math.isfinite(ghi):
        trial = hi - ghi * (hi - lo) / (ghi - glo)
    else:
        trial = 0.5 * (lo + hi)
    return min(max(trial, lo + 1e-12), hi)


@kernel
def illinois_update(trial: float, g: float, lo: float, hi: float, glo: float, ghi: float,
                    side: int):  # fmt: skip
    """(lo, hi, glo, ghi, side, moved_hi) after the value g at ``trial``: g > 0 moves lo,
    else hi (then the trial state is the new best); the end that stays twice is halved."""
    if g > 0.0:
        if side == -1:
            ghi *= 0.5
        return trial, hi, g, ghi, -1, False
    if side == 1:
        glo *= 0.5
    return lo, trial, glo, g, 1, True
