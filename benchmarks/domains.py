"""Declarative domains: plan lengths of the shipped demo tasks, A* against BFS and Fast Downward.

    PYTHONPATH=src python benchmarks/domains.py [--no-bfs] [--no-fd]

Prints one row per shipped task: A* length, expansions and time; BFS length and states (the
optimality check); Fast Downward (A* h^max on the exported PDDL) length where the domain exports.
"""

from __future__ import annotations

import argparse
import sys

from robosr.domains import load_domain, load_tasks, shipped_domains, shipped_tasks
from robosr.domains.search import bfs, plan
from robosr.errors import PlanningError


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-bfs", action="store_true")
    ap.add_argument("--no-fd", action="store_true")
    args = ap.parse_args()
    print("| task | instruction | A* length | A* expanded | A* ms | BFS length | BFS expanded | BFS s | FD length |")
    print("|---|---|---|---|---|---|---|---|---|")
    bad = 0
    for name in shipped_domains():
        domain = load_domain(name)
        for task in load_tasks(shipped_tasks(name), domain):
            w = task.world(domain)
            goal = task.goal(w)
            a = plan(w, goal)
            b = None if args.no_bfs else bfs(w, goal, max_states=2_000_000)
            fd = "-"
            if not args.no_fd:
                try:
                    from robosr.domains.pddl import solve_fd

                    fd = str(len(solve_fd(w, goal, timeout=120).actions))
                except PlanningError:
                    fd = "n/a (rules PDDL cannot say)"
            bad += (b is not None and b.length != a.length) or (task.optimal is not None and a.length != task.optimal)
            print(f"| {task.id} | {task.instruction} | {a.length} | {a.expanded} | {a.seconds * 1000:.1f} | "
                  + (f"{b.length} | {b.expanded} | {b.seconds:.2f} | " if b else "- | - | - | ") + f"{fd} |")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
