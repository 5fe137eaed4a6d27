"""Parallel chunk runners: local worker processes that write their own shards, and Ray tasks.

Local protocol (one pipe per worker, fork start)::

    parent -> worker  ("gen", c, lo, hi)      queue chunk c (each worker has up to DEPTH chunks queued)
    worker -> parent  ("meta", c, metas)      the chunk's keys and types (no prompts); rows stay in the worker
    parent -> worker  ("write", plan)         decisions (compact bitmasks), made in chunk order by the parent
                      ("skip", c)             the build finished before chunk c: drop it
                      ("stop",)
    worker -> parent  ("done", c, entry)      shards written; their manifest entry
                      ("error", c, text)      anything that went wrong in the worker

A worker never waits for decisions: it generates its next queued chunk and, between units, polls
for control messages, so a decided chunk is written promptly and a skipped one is abandoned.  The
parent holds no rows: it decides from keys and merges manifest entries, so the work that grows
with the data (sampling, rendering, Parquet encoding, hashing) runs on every core.
"""

from __future__ import annotations

import contextlib
import traceback
from collections import deque
from collections.abc import Generator
from typing import TYPE_CHECKING, Any

from robosr.errors import ConfigError, DataError, RobosrError

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    from robosr.data.engine import BuildPlan, Merger

DEPTH = 2  # chunks queued per worker: one being generated while the previous waits for its decisions


class _Stop(Exception):
    pass


class _Worker:
    def __init__(self, conn: Connection, bp: BuildPlan) -> None:
        self.conn, self.bp = conn, bp
        self.todo: deque[tuple[int, int, int]] = deque()
        self.held: dict[int, list[Any]] = {}
        self.skipped: set[int] = set()
        self.current = -1

    def handle(self, msg: tuple[Any, ...]) -> None:
        from robosr.data.engine import write_chunk

        kind = msg[0]
        if kind == "gen":
            self.todo.append((msg[1], msg[2], msg[3]))
        elif kind == "write":
            plan = msg[1]
            rows = self.held.pop(plan.index)
            self.conn.send(("done", plan.index, write_chunk(self.bp.out, self.bp.cfg, plan, rows, self.bp.jsonl)))
        elif kind == "skip":
            self.skipped.add(msg[1])
            self.held.pop(msg[1], None)
        else:
            raise _Stop

    def drain(self) -> None:
        while self.conn.poll():
            self.handle(self.conn.recv())

    def run(self) -> None:
        from robosr.data.engine import _unit_rows, unit_meta

        holdout = self.bp.cfg.holdout_families
        while True:
            while not self.todo:
                self.handle(self.conn.recv())
            c, lo, hi = self.todo.popleft()
            if c in self.skipped:
                continue
            self.current = c
            rows = []
            for i in range(lo, hi):
                rows.append(_unit_rows(i))
                self.drain()
                if c in self.skipped:
                    break
            if c in self.skipped:
                continue
            self.held[c] = rows
            self.conn.send(("meta", c, [unit_meta(r, holdout) for r in rows]))
            self.drain()


def _worker_main(conn: Connection, bp: BuildPlan) -> None:
    from robosr.data.engine import init_worker

    w = _Worker(conn, bp)
    try:
        init_worker(bp.config_json)
        w.run()
    except (_Stop, EOFError, KeyboardInterrupt):
        return
    except BaseException as exc:  # report, never hang the parent
        text = str(exc) if isinstance(exc, RobosrError | OSError) else traceback.format_exc()
        with contextlib.suppress(OSError):
            conn.send(("error", w.current, f"{type(exc).__name__}: {text}"))


def local_chunks(bp: BuildPlan, merger: Merger, start: int, workers: int) -> Generator[dict[str, Any], None, None]:
    """Entries of chunks ``start, start+1, ...`` (in order) built by ``workers`` processes."""
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("fork")
    conns: list[Any] = []
    procs = []
    for _ in range(workers):
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_worker_main, args=(child, bp), daemon=True)
        p.start()
        child.close()
        conns.append(parent)
        procs.append(p)
    inflight: dict[Any, set[int]] = {c: set() for c in conns}
    owner: dict[int, Any] = {}
    metas: dict[int, Any] = {}
    entries: dict[int, dict[str, Any]] = {}
    dispatch = decide = emit = start
    final: int | None = None
    try:
        while final is None or emit <= final:
            while final is None and dispatch < bp.n_chunks:
                conn = min(conns, key=lambda k: len(inflight[k]))
                if len(inflight[conn]) >= DEPTH:
                    break
                conn.send(("gen", dispatch, *bp.bounds(dispatch)))
                inflight[conn].add(dispatch)
                owner[dispatch] = conn
                dispatch += 1
            if emit in entries:
                yield entries.pop(emit)
                emit += 1
                continue
            if not owner:
                break  # nothing left in flight (cannot happen before the last chunk is final)
            ready: list[Any] = wait(conns)
            for conn in ready:
                try:
                    msg = conn.recv()
                except EOFError:
                    raise DataError(f"a data-build worker died while building chunk(s) {sorted(inflight[conn])}"
                                    ) from None
                if msg[0] == "error":
                    raise DataError(f"data-build worker failed on chunk {msg[1]}: {msg[2]}")
                if msg[0] == "meta":
                    if msg[1] in owner:  # not skipped meanwhile
                        metas[msg[1]] = msg[2]
                else:  # done
                    entries[msg[1]] = msg[2]
                    inflight[conn].discard(msg[1])
                    del owner[msg[1]]
            while final is None and decide in metas:
                lo, _ = bp.bounds(decide)
                plan = merger.plan_chunk(decide, lo, metas.pop(decide), decide == bp.n_chunks - 1)
                owner[decide].send(("write", plan))
                if plan.final:
                    final = decide
                    for c in [c for c in owner if c > final]:
                        owner[c].send(("skip", c))
                        inflight[owner[c]].discard(c)
                        del owner[c]
                        metas.pop(c, None)
                decide += 1
    finally:  # workers answer "stop" between units; one that does not (or a failed build) is terminated
        for conn, p in zip(conns, procs):
            try:
                conn.send(("stop",))
            except OSError:
                p.terminate()
        for p in procs:
            p.join(timeout=10)
            if p.is_alive():
                p.terminate()
                p.join()
        for conn in conns:
            conn.close()


def ray_chunks(bp: BuildPlan, merger: Merger, start: int, workers: int) -> Generator[dict[str, Any], None, None]:
    """Chunks generated by Ray tasks; the driver decides and writes (Ray workers may be on other hosts)."""
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ConfigError("--engine ray needs the 'ray' extra (pip install 'robosr[ray]')") from exc
    from robosr.data.engine import write_chunk

    @ray.remote
    def chunk_task(cfg: dict[str, Any], lo: int, hi: int) -> Any:
        from robosr.data.engine import generate_chunk, init_worker

        init_worker(cfg)
        return generate_chunk(lo, hi)

    if not ray.is_initialized():
        ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False)
    ref = ray.put(bp.config_json)
    window = max(2, 2 * workers)
    pending: list[tuple[int, Any]] = []
    c = start
    try:
        while c < bp.n_chunks or pending:
            while c < bp.n_chunks and len(pending) < window:
                pending.append((c, chunk_task.remote(ref, *bp.bounds(c))))
                c += 1
            idx, task = pending.pop(0)
            rows, metas = ray.get(task)
            plan = merger.plan_chunk(idx, bp.bounds(idx)[0], metas, idx == bp.n_chunks - 1)
            entry = write_chunk(bp.out, bp.cfg, plan, rows, bp.jsonl)
            yield entry
            if plan.final:
                return
    finally:
        for _, task in pending:
            ray.cancel(task)
