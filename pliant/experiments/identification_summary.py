"""The identification over a benchmark's records: type accuracy and median errors of the
identifier and of the EPC-style fit on the same trials (:mod:`pliant.experiments.identification`
makes the ``identified`` object of each trial's result), and their markdown table.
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


def identification_stats(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The identification over journaled trial ``records`` (their ``result.identified``).

    Returns:
        ``{"trials"`` (records with an ``identified`` object), ``"identifier"`` and ``"epc"``
        (the EPC-style fit of the same points): ``{"identified"`` (with an estimate),
        ``"type_accuracy"`` (share of those of the right type at the end),
        ``"median_axis_error_deg"``, ``"median_radius_error_m"`` (absolute; over those of the
        right type), ``"early"`` (trials that reached the early opening),
        ``"early_type_accuracy"`` (share of those whose type was right then)``}``; the
        identifier's also ``"correct_since_early"`` (share of the early ones whose type was
        right from then to the end) and ``"median_correct_from_s"``.  None where there is
        nothing to count.
    """
    entries = [
        record["result"]["identified"]
        for record in records
        if record["result"].get("identified") is not None
    ]
    early = [entry for entry in entries if entry.get("early") is not None]
    since = [
        entry.get("correct_from_opening") is not None
        and entry["correct_from_opening"] <= entry["early"]["opening"]
        for entry in early
    ]
    correct_from = [
        entry["correct_from_s"] for entry in entries if entry.get("correct_from_s") is not None
    ]
    epc = [
        {**entry.get("epc", {"type": None}), "early": (entry.get("early") or {}).get("epc")}
        for entry in entries
    ]
    return {
        "trials": len(entries),
        "identifier": {
            **_errors(entries),
            "correct_since_early": _share(since),
            "median_correct_from_s": median_or_none(correct_from),
        },
        "epc": _errors(epc),
    }


def _percent(value: float | None) -> str:
    return "–" if value is None else f"{value:.1%}"


def _row(label: str, stats: Mapping[str, Any]) -> str:
    radius = stats["median_radius_error_m"]
    return (
        f"| {label} | {stats['identified']} | {_percent(stats['type_accuracy'])} "
        f"| {_percent(stats['early_type_accuracy'])} "
        f"| {_percent(stats.get('correct_since_early'))} "
        f"| {number(stats['median_axis_error_deg'], 2)} "
        f"| {'–' if radius is None else f'{1e3 * radius:.1f}'} |"
    )


def identification_table(methods: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown: per method and family, the identifier against the EPC-style fit of the same
    points (type accuracy at the end and at 5 cm or 20°, median axis and radius errors at the
    end), from the ``identification`` entries of a benchmark summary; empty when no record
    has one."""
    rows = []
    for name, stats in methods.items():
        groups = {"all": stats.get("identification")} | {
            family: entry.get("identification") for family, entry in stats["families"].items()
        }
        for group, ident in groups.items():
            if ident and ident["trials"]:
                rows.append(_row(f"{name} | {group} | identifier", ident["identifier"]))
                rows.append(_row(f"{name} | {group} | EPC-style fit", ident["epc"]))
    if not rows:
        return ""
    return (
        "\nIdentification (docs/controller.md, Identification): the type at the end of the "
        "trial, once the handle has moved 5 cm or 20°, and right from then on; the errors "
        "at the end, of the trials of the right type:\n\n"
        "| method | family | fit | identified | type right | at 5 cm / 20° | from then on "
        "| axis error median [°] | radius error median [mm] |\n"
        "|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n"
    )
