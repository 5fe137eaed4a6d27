"""Data-engine throughput: samples/s and peak RSS of `--preset paper` builds (and verify speed).

    python benchmarks/bench_data.py                 # 100k samples of the paper mix, 2 workers
    python benchmarks/bench_data.py --full          # the whole 1.6M paper preset
    python benchmarks/bench_data.py --n 20000 --workers 1 --verify-rate 0.05
"""

from __future__ import annotations

import argparse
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100_000, help="samples (paper mix)")
    ap.add_argument("--full", action="store_true", help="the whole paper preset (1.6M)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="keep the dataset here (default: a temp dir)")
    ap.add_argument("--verify-rate", type=float, default=0.02, help="share of samples to re-verify (0: skip)")
    args = ap.parse_args()
    cfg = preset("paper", samples=None if args.full else args.n, seed=args.seed)
    out = args.out or Path(tempfile.mkdtemp(prefix="robosr-bench-"))
    try:
        t0 = time.perf_counter()
        with TreeRss() as tree:
            s = build(cfg, out, workers=args.workers)
        dt = time.perf_counter() - t0
        me, _kids = peak_rss_mb()
        size = sum(f.stat().st_size for f in (out / "data").glob("*.parquet")) / 2**20
        print(f"build: {s.rows} samples, {s.units} units, {s.shards} shards in {dt:.1f}s = {s.rows / dt:.0f} samples/s "
              f"({args.workers} workers, load average {os.getloadavg()[0]:.1f}); peak RSS main {me:.0f} MiB, "
              f"largest worker {tree.peak_child / 1024:.0f} MiB, all processes {tree.peak_total / 1024:.0f} MiB; "
              f"parquet {size:.0f} MiB")
        print(f"counts {s.counts} dropped {s.dropped}")
        if args.verify_rate > 0:
            t0 = time.perf_counter()
            rep = verify_dataset(out, sample_rate=args.verify_rate, workers=args.workers)
            vt = time.perf_counter() - t0
            print(f"verify: {rep.checked} checked ({args.verify_rate:.0%}) in {vt:.1f}s = {rep.checked / vt:.0f} "
                  f"samples/s, {len(rep.bad)} bad")
    finally:
        if args.out is None:
            shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
