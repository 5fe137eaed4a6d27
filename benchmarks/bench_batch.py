"""Batch protocol overhead: seconds robosr spends per export/import round on 180 procedural tasks.

    python benchmarks/bench_batch.py [--per-cell 20] [--seed 0]

The "model" is a deterministic stand-in (the interpreter agent answering each exported reference
prompt), so the figures are robosr's own cost per round: re-running every open episode from its
start with the recorded replies, writing the ended episodes and the next requests.  Prints one line
per round and a JSON summary line.
"""

from __future__ import annotations

import argparse
import json
import re
import tempfile
import time
from pathlib import Path
from typing import Any

from robosr.agents.base import Observation, build_agent
from robosr.bench.batch import import_replies, start_batch
from robosr.schema.wire import from_wire
from robosr.tasks.generate import generate_tasks

_GRAPH = re.compile(r"Current scene graph: (\{.*\})", re.S)


def answer(messages: list[dict[str, Any]]) -> str:
    m = _GRAPH.search(messages[1]["content"])
    assert m is not None
    doc = json.loads(m.group(1))
    instruction = messages[2]["content"].removeprefix(" and user query is ")
    graph = from_wire(doc["nodes"], doc["edges"])
    agent = build_agent("interpreter")
    agent.reset(instruction, graph)
    return agent.act(Observation("t", instruction, graph, 0, "reference"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-cell", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    tasks = generate_tasks(args.per_cell, args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "batch"
        t0 = time.perf_counter()
        rep = start_batch(tasks, "llm", {"model": "stand-in"}, out_dir=out, seed=args.seed)
        rounds = [time.perf_counter() - t0]
        print(f"round {rep.round:2d}: {len(rep.requests):4d} open  {rounds[-1]:6.2f}s (export)")
        while not rep.done:
            assert rep.requests_path is not None
            lines = [json.loads(ln) for ln in rep.requests_path.read_text().splitlines()]
            replies = out / f"replies-{rep.round:02d}.jsonl"
            replies.write_text("".join(json.dumps({"custom_id": ln["custom_id"],
                                                   "reply": answer(ln["body"]["messages"])}) + "\n" for ln in lines))
            t = time.perf_counter()
            rep = import_replies(out, [replies])
            rounds.append(time.perf_counter() - t)
            print(f"round {rep.round:2d}: {len(rep.requests):4d} open  {rounds[-1]:6.2f}s (import)")
        assert rep.summary is not None
        print(json.dumps({"bench": "batch", "tasks": len(tasks), "rounds": rep.round,
                          "seconds_per_round": round(sum(rounds) / len(rounds), 3), "seconds_total": round(sum(rounds), 2),
                          "task_progress": rep.summary["overall"]["task_progress"]}))


if __name__ == "__main__":
    main()
