"""Limit yield of one probe, from its stress history (Sec. 4.3; numpy only).

The limit yield point of a probe is the macroscopic stress where the tangent stiffness
|dSigma / dt| (the stress rate per unit probe strain) falls below a fraction of its
largest value on that probe (the elastic stiffness, reached once the sprung-back contacts
have closed again), interpolated between increments. Why this and not a plastic-strain offset is
explained in ``compaction.probe.procedure``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class YieldPoint:
    Sigma1: float
    Sigma2: float
    t: float  # probe strain at yield
    index: int  # row of the probe history


def tangents(t: np.ndarray, S1: np.ndarray, S2: np.ndarray) -> np.ndarray:
    """|dSigma/dt| over each increment (entry i: from row i - 1 to row i; entry 0 nan)."""
    k = np.full(len(t), np.nan)
    if len(t) > 1:
        k[1:] = np.hypot(np.diff(S1), np.diff(S2)) / np.diff(t)
    return k


def limit_yield(t, S1, S2, fraction: float) -> YieldPoint | None:
    """The limit yield point of one probe: where the tangent |dSigma/dt| falls below
    ``fraction`` times the largest tangent before it (the elastic stiffness of the
    reloading). None if the probe has not got there.

    The tangent over an increment (the secant of its two rows) is the tangent at the
    increment's midpoint to second order in its length, so the crossing is interpolated
    linearly in t between the midpoints of the last increment above the threshold and the
    first below it, and the stress there linearly between the rows on either side. The
    point thus moves with the increment length far less than the row at the end of the
    first increment below would (which moves with it at first order: a probe's knee,
    where the tangent is a few per cent of the elastic one, took 2-80 increments of 2e-5;
    ``benchmarks/probe_increment.py`` measures both rules). ``index`` is that row: the
    probe has found the point once it has got there."""
    t, S1, S2 = (np.asarray(x, dtype=float) for x in (t, S1, S2))
    k = tangents(t, S1, S2)
    k_max = 0.0
    for i in range(1, len(t)):
        if k_max > 0 and k[i] < fraction * k_max:
            # i >= 2 here: k_max > 0 needs an increment before this one
            mid_above, mid_below = 0.5 * (t[i - 2] + t[i - 1]), 0.5 * (t[i - 1] + t[i])
            s = (k[i - 1] - fraction * k_max) / (k[i - 1] - k[i])
            ty = mid_above + s * (mid_below - mid_above)
            return YieldPoint(float(np.interp(ty, t, S1)), float(np.interp(ty, t, S2)), float(ty), i)
        k_max = max(k_max, k[i])
    return None
