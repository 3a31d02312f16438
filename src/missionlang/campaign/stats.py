"""Campaign statistics: Wilson score intervals for the rates, Newcombe's interval for the
difference of two rates, and the aggregation of per-trial records into the campaign's
numbers (the keys of the JSON report).

Formulas (written out here, checked in the tests against published values and
``scipy.stats.binomtest``):

* Wilson score interval for k successes in n trials, p = k / n, z = 1.95996 (95 %):
  centre (p + z²/2n) / (1 + z²/n), half-width z / (1 + z²/n) · sqrt(p(1-p)/n + z²/4n²)
  (Wilson 1927; Newcombe 1998, method 3).
* The difference p1 - p2 with Newcombe's hybrid score interval (Newcombe 1998, method 10):
  [d - sqrt((p1-l1)² + (u2-p2)²), d + sqrt((u1-p1)² + (p2-l2)²)] from the two Wilson
  intervals. It treats the samples as independent; a ``--compare`` campaign runs the same
  seeds, so the paired counts are reported beside it.

Pooled means: a tracking error over a campaign is the mean over every flying tick of every
trial (each trial's mean weighted by its ticks). Imports only the standard library.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["Z95", "newcombe_difference", "summarize", "wilson"]

#: The standard normal's 97.5 % quantile.
Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of the rate k / n (``(nan, nan)`` when n is 0)."""
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    # k = 0 and k = n give exactly 0 and 1 in exact arithmetic; say so despite rounding
    return (0.0 if k == 0 else max(0.0, centre - half),
            1.0 if k == n else min(1.0, centre + half))


def newcombe_difference(k1: int, n1: int, k2: int, n2: int, z: float = Z95
                        ) -> tuple[float, float, float]:
    """p1 - p2 and its 95 % interval (Newcombe's method 10)."""
    if n1 == 0 or n2 == 0:
        return (math.nan, math.nan, math.nan)
    p1, p2 = k1 / n1, k2 / n2
    l1, u1 = wilson(k1, n1, z)
    l2, u2 = wilson(k2, n2, z)
    d = p1 - p2
    return (d, d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2),
            d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2))


def _rate(k: int, n: int) -> dict[str, Any]:
    lo, hi = wilson(k, n)
    return {"k": k, "n": n, "rate": k / n if n else None,
            "interval": [lo, hi] if n else None}


def _pooled(records: Sequence[Mapping[str, Any]], key: str, count_key: str
            ) -> float | None:
    total = 0.0
    ticks = 0
    for r in records:
        tr = r["metrics"]["tracking"]
        value, count = tr.get(key), tr.get("counts", {}).get(count_key, 0)
        if value is not None and count:
            total += value * count
            ticks += count
    return total / ticks if ticks else None


def summarize(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The campaign's numbers from its per-trial records (``run_trial``'s dicts)."""
    attempted = sum(r["metrics"]["packages_attempted"] for r in records)
    picked = sum(r["metrics"]["packages_picked"] for r in records)
    e2e = sum(bool(r["metrics"]["end_to_end"]) for r in records)
    times = [p["time_s"] for r in records for p in r["metrics"]["picks"]
             if p["time_s"] is not None]
    attempts = sum(p["attempts"] for r in records for p in r["metrics"]["picks"])
    sources = Counter(r["metrics"]["tracking"]["source"] for r in records)
    chance: Counter[str] = Counter()
    for r in records:
        chance.update(r.get("chance_faults") or {})
    pick = _rate(picked, attempted)
    end = _rate(e2e, len(records))
    return {
        "pick": pick,
        "end_to_end": end,
        "pick_time_s": {"min": min(times) if times else None,
                        "mean": sum(times) / len(times) if times else None,
                        "max": max(times) if times else None, "n": len(times)},
        "retries": attempts - attempted,
        "mae_m": {"x": _pooled(records, "x_m", "x"), "z": _pooled(records, "z_m", "z")},
        "mae_norm_m": _pooled(records, "norm_m", "norm"),
        "mae_yaw_rad": _pooled(records, "yaw_rad", "yaw"),
        "mae_velocity_m_s": _pooled(records, "velocity_m_s", "velocity"),
        "mae_source": "+".join(sorted(sources)) if sources else "none",
        "outcomes": dict(sorted(Counter(r["outcome"] for r in records).items())),
        "errors": sum(1 for r in records if r.get("error")),
        # success reported, ground truth disagrees (counted as failures in end_to_end)
        "false_successes": sum(1 for r in records if r["metrics"].get("false_success")),
        "chance_faults": dict(sorted(chance.items())),
    }
