"""The ``gsr`` domain file against the built-in ``gsr`` World: agreement and speed on the conformance cases.

    PYTHONPATH=src python benchmarks/gsr_domain.py

For every validator and effects case (tests/fixtures/gsr_conformance): read the command, resolve
and apply it in both (worlds compiled once per scene, outside the timing), and count disagreements
in accepted/refused, reason, message and note.  Prints the cases, the disagreements and the mean
CPU microseconds per command of each (process time: the machine may be shared).
"""

from __future__ import annotations

import gzip
import json
import sys
import time
from pathlib import Path

from robosr.domains import DAction, DomainWorld, load_domain
from robosr.errors import CommandParseError
from robosr.schema.wire import from_wire
from robosr.world import gsr
from robosr.world.model import Outcome, World

FIXTURES = Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "gsr_conformance"


def main() -> int:
    domain = load_domain("gsr")
    rows = []
    for name in ("validator", "effects"):
        with gzip.open(FIXTURES / f"{name}.jsonl.gz", "rt", encoding="utf-8") as f:
            rows += [json.loads(line) for line in f]
    worlds: dict[tuple[tuple[str, ...], tuple[str, ...]], tuple[World, DomainWorld]] = {}
    for r in rows:
        key = (tuple(r["nodes"]), tuple(r["edges"]))
        if key not in worlds:
            g = from_wire(r["nodes"], r["edges"])
            worlds[key] = (World(g, "gsr"), DomainWorld(domain, g))
    t_world = t_domain = 0.0
    differ = 0
    for r in rows:
        w, dw = worlds[(tuple(r["nodes"]), tuple(r["edges"]))]
        text = r["command"]
        t0 = time.process_time()
        try:
            act = w.resolve(gsr.parse_validator_command(text))
            out = act if isinstance(act, Outcome) else w.apply(w.initial, act)
            a = (out.ok, out.reason.value if out.reason else None, out.message, out.note.value if out.note else None)
        except CommandParseError:
            a = None
        t1 = time.process_time()
        try:
            dact = dw.resolve(text)
            dout = dw.apply(dw.initial, dact) if isinstance(dact, DAction) else dact
            b = (dout.ok, dout.reason, dout.message, dout.note)
        except CommandParseError:
            b = None
        t2 = time.process_time()
        t_world += t1 - t0
        t_domain += t2 - t1
        differ += a != b
    n = len(rows)
    print(f"cases {n} (validator + effects), scenes {len(worlds)}, disagreements {differ}")
    print(f"built-in gsr World: {1e6 * t_world / n:.1f} us/command; gsr domain file: {1e6 * t_domain / n:.1f} us/command")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
