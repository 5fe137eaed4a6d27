"""Per-instruction parse time of the shipped ``model`` goal parser on the CPU (load excluded).

    python benchmarks/bench_goal_parse_speed.py [--threads 1 2] [--repeat 2] [--quantize none int8]

Parses the bundled sample's nine instructions and nine of their held-out-b paraphrases (generated
tasks, seed 0) with constrained decoding, after one warm-up parse; prints load time, then mean /
median / max seconds per parse and answer tokens for each thread count and weight format (float32, or
int8 Linear weights: ``quantize=int8``), and how many answers differ from float32's.  The issue's target
is < 1 s.
"""

from __future__ import annotations

import argparse
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--quantize", nargs="+", default=["none"], choices=["none", "int8"])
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
        parser = build_parser("model", quantize="" if q == "none" else q)
        print(f"[{q}] load (GGUF de-quantise + adapter merge{' + int8' if q != 'none' else ''}): "
              f"{time.perf_counter() - t0:.1f} s")
        parser.parse(*cases[0])  # warm-up: llguidance's tokenizer tables, first kernels
        for n in args.threads:
            torch.set_num_threads(n)
            times, toks, texts = [], [], []
            for _ in range(args.repeat):
                for ins, g in cases:
                    t1 = time.perf_counter()
                    out = parser.parse(ins, g)
                    times.append(time.perf_counter() - t1)
                    texts.append(out.text)
                    toks.append(len(parser.lm.tokenizer(out.text)["input_ids"]))  # type: ignore[attr-defined]
            if not reference:
                reference = texts
            diff = sum(a != b for a, b in zip(texts, reference))
            print(f"[{q}] threads {n}: {len(times)} parses, mean {statistics.mean(times):.3f} s, median "
                  f"{statistics.median(times):.3f} s, max {max(times):.3f} s; answer tokens mean "
                  f"{statistics.mean(toks):.1f}; answers differing from the first run: {diff}", flush=True)


if __name__ == "__main__":
    main()
