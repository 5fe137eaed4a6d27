"""Data-engine throughput: build samples/s with 1 and with N workers (wall and CPU time), and verify samples/s.

    python benchmarks/bench_data.py                      # 100k samples of the paper mix: 1 vs 2 workers, full verify
    python benchmarks/bench_data.py --n 300000           # the reliability issue's size (< 2 min per measurement)
    python benchmarks/bench_data.py --full --workers 2   # the whole 1.6M paper preset (2 workers only)
    python benchmarks/bench_data.py --n 20000 --verify-rate 0.1

The machine's load average is printed with every figure: on a shared machine, measure when it is quiet.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import resource
import shutil
import tempfile
import threading
import time
from pathlib import Path

from robosr.data.config import preset
from robosr.data.engine import build
from robosr.data.verify import verify_dataset


def peak_rss_mb() -> tuple[float, float]:
    """(this process, largest finished child) peak resident set size in MiB (Linux: ru_maxrss in KiB)."""
    me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return me, kids


def _rss_kib(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def _children(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out += [int(x) for x in (task / "children").read_text().split()]
        except OSError:
            continue
    return out


class TreeRss:
    """Samples the resident memory of this process plus all its descendants (Linux /proc) every 0.2 s."""

    def __init__(self) -> None:
        self.peak_total = 0
        self.peak_child = 0
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        me = os.getpid()
        while not self._stop.is_set():
            kids, frontier = [], [me]
            while frontier:
                nxt = [c for p in frontier for c in _children(p)]
                kids += nxt
                frontier = nxt
            child = [_rss_kib(k) for k in kids]
            self.peak_child = max(self.peak_child, max(child, default=0))
            self.peak_total = max(self.peak_total, _rss_kib(me) + sum(child))
            self._stop.wait(0.2)

    def __enter__(self) -> TreeRss:
        self._t.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._t.join()


def _digest(out: Path) -> str:
    h = hashlib.sha256()
    for f in sorted((out / "data").glob("*.parquet")):
        h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()


def _cpu() -> float:
    """CPU seconds of this process and its finished children (pool workers count once they are joined)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _load() -> str:
    return "load average " + "/".join(f"{x:.1f}" for x in os.getloadavg())


def _build(cfg: object, out: Path, workers: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    with TreeRss() as tree:
        s = build(cfg, out, workers=workers)  # type: ignore[arg-type]
    dt = time.perf_counter() - t0
    me, _kids = peak_rss_mb()
    size = sum(f.stat().st_size for f in (out / "data").glob("*.parquet")) / 2**20
    print(f"build, {workers} worker(s): {s.rows} samples, {s.units} units, {s.shards} shards in {dt:.1f}s wall, "
          f"{s.cpu_seconds:.1f}s CPU = {s.rows / dt:.0f} samples/s ({_load()}); peak RSS main {me:.0f} MiB, "
          f"largest worker {tree.peak_child / 1024:.0f} MiB, all processes {tree.peak_total / 1024:.0f} MiB; "
          f"parquet {size:.0f} MiB", flush=True)
    return dt, s.cpu_seconds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100_000, help="samples (paper mix)")
    ap.add_argument("--full", action="store_true", help="the whole paper preset (1.6M)")
    ap.add_argument("--workers", type=int, default=2, help="the parallel build/verify (compared with 1 worker)")
    ap.add_argument("--no-baseline", action="store_true", help="skip the 1-worker build")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--verify-rate", type=float, default=1.0, help="share of samples to re-verify (0: skip)")
    args = ap.parse_args()
    cfg = preset("paper", samples=None if args.full else args.n, seed=args.seed)
    tmp = Path(tempfile.mkdtemp(prefix="robosr-bench-"))
    try:
        print(f"{cfg.samples} samples of the paper mix, {os.cpu_count()} CPUs ({_load()})", flush=True)
        base = None
        if not args.no_baseline and args.workers > 1:
            base = _build(cfg, tmp / "w1", 1)
        par = _build(cfg, tmp / "wn", args.workers)
        if base is not None:
            same = _digest(tmp / "w1") == _digest(tmp / "wn")
            print(f"speed-up with {args.workers} workers: {base[0] / par[0]:.2f}x wall "
                  f"(CPU {base[1]:.1f}s vs {par[1]:.1f}s); shards byte-identical: {same}")
            shutil.rmtree(tmp / "w1")
        if args.verify_rate > 0:
            for w in sorted({1, args.workers}) if args.n <= 100_000 else [args.workers]:
                t0, c0 = time.perf_counter(), _cpu()
                rep = verify_dataset(tmp / "wn", sample_rate=args.verify_rate, workers=w)
                vt, vc = time.perf_counter() - t0, _cpu() - c0
                print(f"verify, {w} worker(s): {rep.checked} checked ({args.verify_rate:.0%}) in {vt:.1f}s wall, "
                      f"{vc:.1f}s CPU = {rep.checked / vt:.0f} samples/s, {len(rep.bad)} bad ({_load()})", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
