"""Endpoint faults through the ``llm`` agent (issue 10): per fault, the wall time of one turn, how it is
classified, and how many reply bytes could reach a record.

Runs the fake OpenAI-compatible server of the test suite (``tests/agents/fake_openai.py``, on
127.0.0.1) and one ``run_episode`` per fault with ``timeout=3``, ``deadline=10`` and
``retries=2`` (the issue's setting: a trickling server used to take 20 s per turn with
``timeout=3``, a 30 MB reply was stored whole).  Options: ``--timeout S``, ``--deadline S``,
``--json-only``.  Prints a table and one JSON line ``{"bench": "endpoint", ...}``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.agents.fake_openai import FakeServer, Reply, completion, sse

from robosr.agents.base import build_agent
from robosr.bench.records import episode_to_json
from robosr.bench.runner import run_episode
from robosr.errors import RobosrError
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

FAULTS = {
    "ok (sse)": lambda body, n: sse("Action: END"),
    "500 then ok": lambda body, n: Reply(500, {"error": "x"}) if n == 1 else sse("Action: END"),
    "429 Retry-After 1": lambda body, n: Reply(429, {"error": "x"}, {"Retry-After": "1"}) if n == 1 else sse("END"),
    "503 always": lambda body, n: Reply(503, {"error": "down"}, {"Retry-After": "0.2"}),
    "hang": lambda body, n: Reply(hang=600.0),
    "trickle 1 B/50 ms": lambda body, n: Reply(body=completion("Action: END"), trickle=0.05),
    "connection reset": lambda body, n: Reply(reset=True),
    "garbage 200": lambda body, n: Reply(body=b"<html>502 Bad Gateway</html>", content_type="text/html"),
    "huge 30 MB": lambda body, n: Reply(huge=30_000_000),
    "binary": lambda body, n: Reply(body=b"\x89PNG\r\n\x1a\n" + bytes(range(256)), content_type="image/png"),
    "401": lambda body, n: Reply(401, {"error": {"message": "invalid api key"}}),
    "404": lambda body, n: Reply(404, {"error": {"message": "model not found"}}),
    "200, content null": lambda body, n: Reply(body=completion(None)),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--timeout", type=float, default=3.0)
    ap.add_argument("--deadline", type=float, default=10.0)
    ap.add_argument("--json-only", action="store_true")
    args = ap.parse_args()
    task = load_gsr_tasks(sample_configs_path())[0]
    rows = []
    for name, respond in FAULTS.items():
        server = FakeServer(respond)
        try:
            agent = build_agent("llm", base_url=server.url, model="m", api_key_env="", retries=2,
                                timeout=args.timeout, deadline=args.deadline)
            t0 = time.perf_counter()
            try:
                rec = run_episode(task, agent, max_steps=1)
                outcome, stored = rec.end_reason.value, len(json.dumps(episode_to_json(rec)))
            except RobosrError as exc:
                outcome, stored = f"stops the run ({type(exc).__name__})", 0
            seconds = time.perf_counter() - t0
        finally:
            server.close()
        rows.append({"fault": name, "seconds": round(seconds, 2), "outcome": outcome, "requests": len(server.requests),
                     "record_bytes": stored})
    if not args.json_only:
        print(f"timeout={args.timeout:g} s, deadline={args.deadline:g} s, retries=2 (one turn each)\n")
        print(f"| {'fault':<20} | {'s/turn':>6} | {'requests':>8} | {'record bytes':>12} | outcome")
        print(f"|{'-' * 22}|{'-' * 8}|{'-' * 10}|{'-' * 14}|---------")
        for r in rows:
            print(f"| {r['fault']:<20} | {r['seconds']:>6.2f} | {r['requests']:>8} | {r['record_bytes']:>12} | "
                  f"{r['outcome']}")
    print(json.dumps({"bench": "endpoint", "timeout": args.timeout, "deadline": args.deadline, "faults": rows}))


if __name__ == "__main__":
    main()
