"""The identification over a benchmark's records: type accuracy and median errors of the
identifier, of the identifier without the grasp correction and of the EPC-style fit on the same
trials (:mod:`pliant.experiments.identification` makes the ``identified`` object of each
trial's result), and their markdown table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from pliant.experiments.statistics import median_or_none, number


def _share(flags: Sequence[bool]) -> float | None:
    return sum(flags) / len(flags) if flags else None


def _errors(entries: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """What a fit made of ``entries`` (``identified`` objects, or their ``epc``): how many
    were judged, the share of the right type, and over those the median axis error and the
    median absolute radius error; at the :data:`~pliant.experiments.identification.
    EARLY_TRAVEL_M` / ``EARLY_ANGLE_RAD`` opening, the share of the right type (no estimate
    yet counts as wrong)."""
    judged = [entry for entry in entries if entry.get("type") is not None]
    axes = [entry["axis_error_deg"] for entry in judged if entry["axis_error_deg"] is not None]
    radii = [
        abs(entry["radius_error_m"]) for entry in judged if entry["radius_error_m"] is not None
    ]
    early = [entry["early"] for entry in entries if entry.get("early") is not None]
    return {
        "identified": len(judged),
        "type_accuracy": _share([entry["type_correct"] for entry in judged]),
        "median_axis_error_deg": median_or_none(axes),
        "median_radius_error_m": median_or_none(radii),
        "early": len(early),
        "early_type_accuracy": _share([bool(entry.get("type_correct")) for entry in early]),
    }


def _correct_since_early(entries: Sequence[Mapping[str, Any]]) -> float | None:
    """The share of ``entries`` that reached the early opening whose type was right from then
    to the end (``correct_from_opening`` at most the ``early`` opening)."""
    since = [
        entry.get("correct_from_opening") is not None
        and entry["correct_from_opening"] <= entry["early"]["opening"]
        for entry in entries
        if entry.get("early") is not None
    ]
    return _share(since)


def identification_stats(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The identification over journaled trial ``records`` (their ``result.identified``).

    Returns:
        ``{"trials"`` (records with an ``identified`` object), ``"identifier"``,
        ``"uncorrected"`` (the identifier without the grasp correction) and ``"epc"`` (the
        EPC-style fit of the hand's path), each ``{"identified"`` (with an estimate),
        ``"type_accuracy"`` (share of those of the right type at the end),
        ``"median_axis_error_deg"``, ``"median_radius_error_m"`` (absolute; over those of the
        right type), ``"early"`` (trials that reached the early opening),
        ``"early_type_accuracy"`` (share of those whose type was right then)``}``; the two
        identifiers' also ``"correct_since_early"`` (share of the early ones whose type was
        right from then to the end) and ``"median_correct_from_s"``.  None where there is
        nothing to count.
    """
    entries = [
        record["result"]["identified"]
        for record in records
        if record["result"].get("identified") is not None
    ]
    stats: dict[str, Any] = {"trials": len(entries)}
    for name in ("identifier", "uncorrected"):
        fits = [_baseline(entry, name) for entry in entries]
        correct_from = [
            fit["correct_from_s"] for fit in fits if fit.get("correct_from_s") is not None
        ]
        stats[name] = {
            **_errors(fits),
            "correct_since_early": _correct_since_early(fits),
            "median_correct_from_s": median_or_none(correct_from),
        }
    stats["epc"] = _errors([_baseline(entry, "epc") for entry in entries])
    return stats


def _baseline(entry: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    """The fit ``name`` of an ``identified`` entry (``identifier``: the entry itself), with
    its own ``early`` judgement (and the early opening); type None where it has none."""
    early = entry.get("early")
    if name == "identifier":
        return entry
    own_early = None if early is None else {"opening": early["opening"], **early[name]}
    return {**entry.get(name, {"type": None}), "early": own_early}


FITS = (("identifier", "identifier"), ("uncorrected", "uncorrected"), ("epc", "EPC-style fit"))
"""The fits of an ``identification`` entry, and their names in the tables."""


def _percent(value: float | None) -> str:
    return "–" if value is None else f"{value:.1%}"


def _right(stats: Mapping[str, Any]) -> str:
    """Trials of the right type at the end over trials with an estimate: "26/27"."""
    if not stats["identified"]:
        return "–"
    return f"{round(stats['type_accuracy'] * stats['identified'])}/{stats['identified']}"


def _row(label: str, stats: Mapping[str, Any]) -> str:
    radius = stats["median_radius_error_m"]
    return (
        f"| {label} | {_right(stats)} | {_percent(stats['early_type_accuracy'])} "
        f"| {_percent(stats.get('correct_since_early'))} "
        f"| {number(stats['median_axis_error_deg'], 3)} "
        f"| {'–' if radius is None else f'{1e3 * radius:.2f}'} |"
    )


def identification_table(methods: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown, from the ``identification`` entries of a benchmark summary: per method, the
    identifier, the uncorrected identifier and the EPC-style fit over all trials (type right
    at the end, at 5 cm or 20° and from then on, median axis and radius errors at the end),
    then the type right at the end by family; empty when no record has one."""
    named = {
        name: stats
        for name, stats in methods.items()
        if stats.get("identification") and stats["identification"]["trials"]
    }
    if not named:
        return ""
    text = (
        "\nIdentification (docs/controller.md §8): the identifier, the same on the hand's path "
        "without the grasp correction (uncorrected), the EPC-style fit of that path; the type "
        "at the end of the trial, once the handle has moved 5 cm or 20° and from then on; the "
        "errors at the end, over the trials of the right type:\n\n"
        "| method | fit | type right | at 5 cm / 20° | from then on | axis error median [°] "
        "| radius error median [mm] |\n|---|---|---|---|---|---|---|\n"
    )
    for name, stats in named.items():
        for key, label in FITS:
            text += _row(f"{name} | {label}", stats["identification"][key]) + "\n"
    families = list(next(iter(named.values()))["families"])
    text += "\nType right at the end, by family:\n\n| method | fit | " + " | ".join(families)
    text += " |\n" + "|---" * (len(families) + 2) + "|\n"
    for name, stats in named.items():
        for key, label in FITS:
            cells = [
                _right(stats["families"][family]["identification"][key])
                if stats["families"][family].get("identification")
                else "–"
                for family in families
            ]
            text += f"| {name} | {label} | " + " | ".join(cells) + " |\n"
    return text
