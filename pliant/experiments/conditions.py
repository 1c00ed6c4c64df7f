"""What made a trial hard, from its described spec: the latch, the d0 error, the force to start.

A method that pushes along d0 until the mechanism moves (every method of the registry while a
latch holds: nothing else tells it the way) must push about ``F / cos θ`` along d0 to get a
force ``F`` along the path, ``θ`` the d0 error. ``F`` is what starts the mechanism from closed:
the latch's hold plus what its weight and spring push it shut with
(:func:`pliant.sim.mechanisms.start_force_n`). Above the supervisor's force limit, no such
method can open the trial within that limit: :func:`beyond_force_limit` counts those trials, so
that a suite's success rate is read against what the limit allows.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from pliant.control.supervisor import SupervisorParams
from pliant.experiments.suites import family_of
from pliant.sim.mechanisms import mechanism_from_dict, start_force_n

FORCE_LIMIT_N = SupervisorParams().force_limit_n
"""The supervisor's force limit of every trial [N] (``SupervisorParams`` default)."""


def failure_conditions(spec: Mapping[str, Any]) -> dict[str, Any]:
    """What made a trial hard, from its described spec (``TrialSpec.describe()``).

    Returns:
        ``breakaway_force_n`` (None without a latch, or one of 0 N); ``d0_error_deg``;
        ``breakaway_push_n``, the force along d0 that breaks the latch alone away,
        ``F / cos θ`` (None without a latch); ``start_force_n``, the force along the path that
        starts the mechanism from closed (latch or friction, weight, spring; module docstring);
        ``start_push_n``, that over ``cos θ`` (None when the mechanism opens by itself).
    """
    latch = spec["mechanism"].get("latch")
    force = float(latch["breakaway_force_n"]) if latch else 0.0
    force = force if force > 0.0 else None  # a break-away of 0 N is no latch
    error = float(spec["d0_error_deg"])
    cos_error = max(math.cos(math.radians(error)), 1e-9)
    start = start_force_n(mechanism_from_dict(spec["mechanism"]))
    return {
        "breakaway_force_n": force,
        "d0_error_deg": error,
        "breakaway_push_n": None if force is None else force / cos_error,
        "start_force_n": start,
        "start_push_n": start / cos_error if start > 0.0 else None,
    }


def trial_conditions(
    records: Mapping[str, Sequence[Mapping[str, Any]]],
) -> dict[str, dict[str, Any]]:
    """:func:`failure_conditions` of each trial in ``records`` (per method, its records), once
    per trial: every method runs the same spec."""
    conditions: dict[str, dict[str, Any]] = {}
    for chosen in records.values():
        for record in chosen:
            if record["trial"] not in conditions:
                conditions[record["trial"]] = failure_conditions(record["spec"])
    return conditions


def beyond_force_limit(
    records: Mapping[str, Sequence[Mapping[str, Any]]],
    limit_n: float = FORCE_LIMIT_N,
    conditions: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, dict[str, Any]]:
    """Per family, the trials whose start needs more than ``limit_n`` along d0.

    Args:
        records: per method, its trial records (``trial``, ``spec``, ``result``); every
            method runs the same specs, so each trial is judged once.
        limit_n: the force limit [N].
        conditions: :func:`trial_conditions` of ``records`` if already computed, else None.

    Returns:
        ``{family: {"trials": n, "beyond": k, "opened": {method: j}}}``: of the family's ``n``
        trials with a record, ``k`` need more than the limit, and method ``j`` of those opened.
    """
    if conditions is None:
        conditions = trial_conditions(records)
    beyond: dict[str, bool] = {}
    counts: dict[str, dict[str, Any]] = {}
    for method, chosen in records.items():
        for record in chosen:
            trial = record["trial"]
            if trial not in beyond:
                push = conditions[trial]["start_push_n"]
                beyond[trial] = push is not None and push > limit_n
                entry = counts.setdefault(
                    family_of(trial), {"trials": 0, "beyond": 0, "opened": {}}
                )
                entry["trials"] += 1
                entry["beyond"] += beyond[trial]
            entry = counts[family_of(trial)]
            opened = beyond[trial] and record["result"]["outcome"] == "opened"
            entry["opened"][method] = entry["opened"].get(method, 0) + opened
    return counts
