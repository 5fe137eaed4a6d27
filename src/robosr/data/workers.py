"""Parallel chunk runners: local worker processes that write their own shards, and Ray tasks.

Local protocol (one pipe per worker, fork start)::

    parent -> worker  ("gen", c, lo, hi)      generate chunk c
    worker -> parent  ("meta", c, metas)      the chunk's keys and types (no prompts)
    parent -> worker  ("write", plan)         decisions, made in chunk order by the parent
                      ("skip",)               the build finished before chunk c
    worker -> parent  ("done", c, entry)      shards written; their manifest entry
    worker -> parent  ("error", c, text)      anything that went wrong in the worker

The parent holds no rows: it decides from keys and merges manifest entries, so the work that grows
with the data (sampling, rendering, Parquet encoding, hashing) runs on every core.
"""

from __future__ import annotations

import contextlib
import traceback
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from robosr.errors import ConfigError, DataError, RobosrError

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    from robosr.data.engine import BuildPlan, Merger


def _worker_main(conn: Connection, bp: BuildPlan) -> None:
    from robosr.data.engine import generate_chunk, init_worker, write_chunk

    c = -1
    try:
        init_worker(bp.config_json)
        while True:
            msg = conn.recv()
            if msg[0] == "stop":
                return
            _, c, lo, hi = msg
            rows, metas = generate_chunk(lo, hi)
            conn.send(("meta", c, metas))
            reply = conn.recv()
            if reply[0] == "write":
                conn.send(("done", c, write_chunk(bp.out, bp.cfg, reply[1], rows, bp.jsonl)))
            elif reply[0] == "stop":
                return
    except (EOFError, KeyboardInterrupt):
        return
    except BaseException as exc:  # report, never hang the parent
        text = str(exc) if isinstance(exc, RobosrError | OSError) else traceback.format_exc()
        with contextlib.suppress(OSError):
            conn.send(("error", c, f"{type(exc).__name__}: {text}"))


def local_chunks(bp: BuildPlan, merger: Merger, start: int, workers: int) -> Iterator[dict[str, Any]]:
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
    idle = list(conns)
    busy: dict[Any, int] = {}
    metas: dict[int, tuple[Any, Any]] = {}
    entries: dict[int, dict[str, Any]] = {}
    dispatch = decide = emit = start
    final: int | None = None
    try:
        while final is None or emit <= final:
            while idle and final is None and dispatch < bp.n_chunks:
                conn = idle.pop()
                lo, hi = bp.bounds(dispatch)
                conn.send(("gen", dispatch, lo, hi))
                busy[conn] = dispatch
                dispatch += 1
            if emit in entries:
                yield entries.pop(emit)
                emit += 1
                continue
            if not busy:
                break  # nothing left to generate (cannot happen before the last chunk is final)
            ready: list[Any] = wait(list(busy))
            for conn in ready:
                try:
                    msg = conn.recv()
                except EOFError:
                    raise DataError(f"a data-build worker died while building chunk {busy.get(conn)}") from None
                if msg[0] == "error":
                    raise DataError(f"data-build worker failed on chunk {msg[1]}: {msg[2]}")
                if msg[0] == "meta":
                    if final is not None and msg[1] > final:
                        conn.send(("skip",))
                        del busy[conn]
                        idle.append(conn)
                    else:
                        metas[msg[1]] = (conn, msg[2])
                else:  # done
                    entries[msg[1]] = msg[2]
                    del busy[conn]
                    idle.append(conn)
            while final is None and decide in metas:
                conn, m = metas.pop(decide)
                lo, _ = bp.bounds(decide)
                plan = merger.plan_chunk(decide, lo, m, decide == bp.n_chunks - 1)
                conn.send(("write", plan))
                if plan.final:
                    final = decide
                decide += 1
            if final is not None:
                for c in [c for c in metas if c > final]:
                    conn, _ = metas.pop(c)
                    conn.send(("skip",))
                    del busy[conn]
                    idle.append(conn)
    finally:  # workers still busy here only generate chunks past the last one (or the build failed)
        for conn, p in zip(conns, procs):
            if conn in busy:
                p.terminate()
            else:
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


def ray_chunks(bp: BuildPlan, merger: Merger, start: int, workers: int) -> Iterator[dict[str, Any]]:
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
