"""Per-instruction parse time of the shipped ``model`` goal parser on the CPU (load excluded).

    python benchmarks/bench_goal_parse_speed.py [--threads 1 2] [--repeat 2] [--quantize none nodraft int8] [--ablate]

Parses the bundled sample's nine instructions and nine of their held-out-b paraphrases (generated
tasks, seed 0) with constrained decoding, after one warm-up parse; prints load time, then mean /
median / max seconds per parse and answer tokens for each thread count and weight format (``none``:
float32 with an int8 copy drafting its greedy answers, as shipped; ``nodraft``: float32 alone; ``int8``:
int8 Linear weights alone, ``quantize=int8``), how many answers differ from the first format's and how
many parses searched past the greedy answer because it left instruction words unexplained.  The issue's
target is < 1 s.  ``--ablate`` times each parse three ways in turn, on the same machine at the same moment
(so a shared machine's load falls on all three alike): as shipped, without the prompt opening's cached
keys and values, and without both that and the allowed-rows-only output head; the answers must agree.
"""

from __future__ import annotations

import argparse
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--quantize", nargs="+", default=["none"], choices=["none", "nodraft", "int8"],
                    help="none: float32 drafted by int8 (as shipped); nodraft: float32 alone; int8: int8 alone")
    ap.add_argument("--ablate", action="store_true", help="interleaved timing with the decoding shortcuts off")
    args = ap.parse_args()
    import torch

    from robosr.agents.goalparse import build_parser
    from robosr.tasks.generate import generate_tasks
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from robosr.tasks.paraphrase import paraphrase

    cases = [(t.instruction, t.graph) for t in load_gsr_tasks(sample_configs_path())]
    cases += [(paraphrase(t, 0, "b"), t.graph) for t in generate_tasks(1, 0)]
    reference: list[str] = []
    for q in args.quantize:
        t0 = time.perf_counter()
        parser = build_parser("model", quantize="int8" if q == "int8" else "", draft=q == "none")
        print(f"[{q}] load (GGUF de-quantise + adapter merge{' + int8' if q != 'nodraft' else ''}): "
              f"{time.perf_counter() - t0:.1f} s")
        parser.parse(*cases[0])  # warm-up: llguidance's tokenizer tables, first kernels
        if args.ablate:
            ablate(parser, cases, args.threads, args.repeat, q)
            continue
        for n in args.threads:
            torch.set_num_threads(n)
            times, toks, texts, beamed = [], [], [], 0
            for _ in range(args.repeat):
                for ins, g in cases:
                    t1 = time.perf_counter()
                    out = parser.parse(ins, g)
                    times.append(time.perf_counter() - t1)
                    texts.append(out.text)
                    beamed += out.detail.startswith(("beam alternative", "decoded with", "no alternative"))
                    toks.append(len(parser.lm.tokenizer(out.text)["input_ids"]))  # type: ignore[attr-defined]
            if not reference:
                reference = texts
            diff = sum(a != b for a, b in zip(texts, reference))
            print(f"[{q}] threads {n}: {len(times)} parses, mean {statistics.mean(times):.3f} s, median "
                  f"{statistics.median(times):.3f} s, max {max(times):.3f} s; answer tokens mean "
                  f"{statistics.mean(toks):.1f}; answers differing from the first run: {diff}; searched past the "
                  f"greedy answer (it left words unexplained): {beamed}", flush=True)


def ablate(parser, cases, threads, repeat, q):  # type: ignore[no-untyped-def]
    """Each case parsed as shipped, without the prefix cache, and with neither shortcut, in turn."""
    import torch

    prefix = parser.prefix
    ways = {"shipped": (prefix, False), "no prefix cache": (None, False),
            "no prefix cache, full output head": (None, True)}
    for n in threads:
        torch.set_num_threads(n)
        times: dict[str, list[float]] = {w: [] for w in ways}
        diff = 0
        for _ in range(repeat):
            for ins, g in cases:
                texts = []
                for way, (cached, full_head) in ways.items():
                    parser.prefix = cached
                    t1 = time.perf_counter()
                    texts.append(parser.goal_text(ins, g, full_head=full_head))
                    times[way].append(time.perf_counter() - t1)
                diff += len(set(texts)) > 1
        parser.prefix = prefix
        for way, ts in times.items():
            print(f"[{q}] threads {n}, {way}: {len(ts)} parses, mean {statistics.mean(ts):.3f} s, "
                  f"median {statistics.median(ts):.3f} s, max {max(ts):.3f} s", flush=True)
        print(f"[{q}] threads {n}: parses whose answers differ between the three: {diff}", flush=True)


if __name__ == "__main__":
    main()
