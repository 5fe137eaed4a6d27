"""Issue 10's closing-note table: run every bad-input case of ``tests/cli/bad_input_cases.py`` and count outcomes.

    PYTHONPATH=src python benchmarks/bad_inputs.py [--verbose] [--group 'bench gsr']

Prints cases tried, clear error, correct, crash, silent wrong, data lost (overall and per command group);
``--verbose`` adds one line per case that is not a clear error or correct.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.cli.bad_input_cases import CASES
from tests.cli.bad_inputs import CATEGORIES, classify, counts


def main(argv: list[str]) -> int:
    verbose = "--verbose" in argv
    only = argv[argv.index("--group") + 1] if "--group" in argv else None
    t0 = time.perf_counter()
    results = []
    for case in CASES:
        if only is not None and case.group != only:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            cat, detail = classify(case, Path(tmp))
        results.append((case, cat, detail))
        if verbose and cat not in ("clear error", "correct"):
            print(f"{cat:12s} {case.id}: {detail[:200]}")
    groups = sorted({c.group for c, _, _ in results}, key=[c.group for c in CASES].index)
    head = ["group", "cases tried", *CATEGORIES]
    print("| " + " | ".join(head) + " |")
    print("|---" + "|---:" * (len(head) - 1) + "|")
    for g in [*groups, "all"]:
        sel = [r for r in results if g == "all" or r[0].group == g]
        c = counts(sel)
        name = f"**{g}**" if g == "all" else g
        print(f"| {name} | {len(sel)} | " + " | ".join(str(c[k]) for k in CATEGORIES) + " |")
    print(f"\n{len(results)} cases in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
