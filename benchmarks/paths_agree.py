"""The compiled path against the numpy reference on a whole suite: outcomes and metrics.

Runs ``pliant bench`` twice on the same suite and methods, once on the numpy path
(``PLIANT_KERNELS`` unset) and once on the compiled path (``PLIANT_KERNELS=numba``), into
``OUT/numpy`` and ``OUT/numba`` (each resumable, as ``pliant bench`` is), then compares them
trial by trial: the outcome, and every metric of ``result.json`` as a relative difference
``|a − b| / max(|a|, |b|)`` (two missing values agree; one missing is a difference of 1). It
prints, per method, the trials compared, those whose outcome differs, the largest relative
metric difference (which metric, which trial) and the trials above ``--tolerance``; ``--json``
prints the same as one object. Issue 11 asks for identical outcomes and metrics within 1e-6.

Usage::

    python benchmarks/paths_agree.py                                   # smoke, gated
    python benchmarks/paths_agree.py --methods gated,quick --workers 2
    python benchmarks/paths_agree.py --compare results/a results/b     # two existing benches
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

DEFAULT_OUT = Path("results/paths_agree")
TOLERANCE = 1e-6


def run_bench(out: Path, suite: str, methods: str, workers: int, compiled: bool) -> None:
    """``pliant bench`` into ``out`` on one path (a child process with its own environment)."""
    env = {key: value for key, value in os.environ.items() if key != "PLIANT_KERNELS"}
    if compiled:
        env["PLIANT_KERNELS"] = "numba"
    command = [sys.executable, "-m", "pliant", "bench", "--suite", suite, "--methods", methods]
    command += ["--workers", str(workers), "--out", str(out)]
    subprocess.run(command, env=env, check=True, stdout=subprocess.DEVNULL)


def records(bench: Path) -> dict[str, dict[str, Any]]:
    """Every trial record of a benchmark directory by ``method/trial``."""
    found = {}
    for path in sorted(bench.glob("*/*.json")):
        found[f"{path.parent.name}/{path.stem}"] = json.loads(path.read_text(encoding="utf-8"))
    return found


def relative_difference(a: Any, b: Any) -> float:
    """``|a − b| / max(|a|, |b|)``; 0 for two equal or two missing values, 1 for one missing."""
    if a is None or b is None:
        return 0.0 if a is b else 1.0
    a, b = float(a), float(b)
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    return abs(a - b) / max(abs(a), abs(b))


def compare(reference: Path, other: Path, tolerance: float) -> dict[str, Any]:
    """Per method in both: trials compared, outcome differences, the largest metric difference,
    and the trials of those methods that only one directory holds."""
    ref, oth = records(reference), records(other)
    methods: dict[str, dict[str, Any]] = {}
    for name in sorted(set(ref) & set(oth)):
        method = name.split("/", 1)[0]
        stats = methods.setdefault(
            method,
            {"trials": 0, "outcome_differs": [], "max_rel": 0.0, "worst": None, "above": []},
        )
        stats["trials"] += 1
        a, b = ref[name]["result"], oth[name]["result"]
        if a["outcome"] != b["outcome"]:
            stats["outcome_differs"].append(f"{name}: {a['outcome']} / {b['outcome']}")
        worst = 0.0
        for key in sorted(set(a.get("metrics", {})) | set(b.get("metrics", {}))):
            diff = relative_difference(a["metrics"].get(key), b["metrics"].get(key))
            worst = max(worst, diff)
            if diff > stats["max_rel"]:
                stats["max_rel"], stats["worst"] = diff, f"{name} {key}"
        if worst > tolerance:
            stats["above"].append(name)
    common = {name.split("/", 1)[0] for name in ref} & {name.split("/", 1)[0] for name in oth}
    return {
        "reference": str(reference),
        "other": str(other),
        "tolerance": tolerance,
        "only_in_one": sorted(n for n in set(ref) ^ set(oth) if n.split("/", 1)[0] in common),
        "methods": methods,
    }


def table(result: dict[str, Any]) -> str:
    """The comparison as a Markdown table."""
    lines = [
        f"{result['reference']} against {result['other']} (tolerance {result['tolerance']:g})",
        "",
        "| method | trials | outcome differs | largest relative metric difference | above |",
        "|---|---|---|---|---|",
    ]
    for method, stats in result["methods"].items():
        lines.append(
            f"| {method} | {stats['trials']} | {len(stats['outcome_differs'])} "
            f"| {stats['max_rel']:.3g} ({stats['worst'] or '–'}) | {len(stats['above'])} |"
        )
    for method, stats in result["methods"].items():
        for line in stats["outcome_differs"]:
            lines.append(f"- {method}: outcome differs, {line}")
    if result["only_in_one"]:
        lines.append(f"- in one directory only: {', '.join(result['only_in_one'])}")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="smoke")
    parser.add_argument("--methods", default="gated")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--tolerance", type=float, default=TOLERANCE)
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("REFERENCE", "OTHER"))
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    if not args.tolerance >= 0:
        parser.error(f"--tolerance must be >= 0, got {args.tolerance}")
    if args.compare is not None:
        reference, other = args.compare
    else:
        reference, other = args.out / "numpy", args.out / "numba"
        run_bench(reference, args.suite, args.methods, args.workers, compiled=False)
        run_bench(other, args.suite, args.methods, args.workers, compiled=True)
    result = compare(reference, other, args.tolerance)
    print(json.dumps(result, indent=2) if args.json else table(result))
    differs = any(s["outcome_differs"] for s in result["methods"].values())
    return 1 if differs or result["only_in_one"] else 0


if __name__ == "__main__":
    sys.exit(main())
