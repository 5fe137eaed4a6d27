"""Sample lengths at a glance: token (or character) histograms per task type, as text and PNG.

``max_length`` in a training recipe is a token budget, so ``robosr data stats
--tokenizer DIR`` tokenises the prompts (with the tokenizer's chat template,
as the trainers see them) and answers of a built dataset; without a tokenizer
it shows the character histograms already kept in the manifest.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError

BAR = 40  # characters of the longest text bar


def _nice(step: float) -> int:
    for e in range(0, 10):
        for m in (1, 2, 5):
            if m * 10**e >= step:
                return int(m * 10**e)
    return int(step)


Counts = dict[int, int]  # length -> number of samples


def histogram(counts: Mapping[int, int], bins: int = 12) -> list[tuple[int, int, int]]:
    """``(lo, hi, samples)`` bins of a round width covering every length (lo inclusive, hi exclusive)."""
    if not counts:
        return []
    low, top = min(counts), max(counts)
    width = _nice(max(1, (top - low + 1) / bins))
    first = low // width
    out = [0] * (top // width - first + 1)
    for v, c in counts.items():
        out[v // width - first] += c
    return [((first + i) * width, (first + i + 1) * width, c) for i, c in enumerate(out)]


def _pct(counts: Mapping[int, int], q: float) -> int:
    n = sum(counts.values())
    acc = 0
    for v in sorted(counts):
        acc += counts[v]
        if acc > q * (n - 1):
            return v
    return max(counts)


def render_histogram(title: str, counts: Mapping[int, int], unit: str) -> str:
    """A text histogram with n, mean, p50, p95 and max in its heading."""
    n = sum(counts.values())
    if not n:
        return f"{title}: no samples\n"
    mean = sum(v * c for v, c in counts.items()) / n
    head = (f"{title} ({unit}): n={n} mean={mean:.0f} p50={_pct(counts, 0.5)} p95={_pct(counts, 0.95)} "
            f"max={max(counts)}")
    bins = histogram(counts)
    most = max(c for _, _, c in bins)
    lines = [head]
    for lo, hi, c in bins:
        lines.append(f"  {lo:>7}-{hi - 1:<7} {'█' * round(BAR * c / most):<{BAR}} {c}")
    return "\n".join(lines) + "\n"


def token_lengths(rows: Iterable[Mapping[str, Any]], tokenizer: Any, *, limit: int | None = None
                  ) -> dict[str, dict[str, Counts]]:
    """Per task type, prompt and answer token counts (prompt = chat template up to the assistant turn)."""
    out: dict[str, dict[str, Counts]] = {}
    templated = bool(getattr(tokenizer, "chat_template", None))
    for i, row in enumerate(rows):
        if limit is not None and i >= limit:
            break
        msgs = [{"role": m["role"], "content": m["content"]} for m in row["messages"]]
        if templated:
            ids = tokenizer.apply_chat_template(msgs[:-1], add_generation_prompt=True, tokenize=True)
            prompt = len(ids["input_ids"] if isinstance(ids, Mapping) else ids)
        else:
            prompt = sum(len(tokenizer.encode(m["content"], add_special_tokens=False)) for m in msgs[:-1])
        answer = len(tokenizer.encode(msgs[-1]["content"], add_special_tokens=False))
        per = out.setdefault(str(row["task_type"]), {"prompt": {}, "answer": {}})
        per["prompt"][prompt] = per["prompt"].get(prompt, 0) + 1
        per["answer"][answer] = per["answer"].get(answer, 0) + 1
    return out


def char_lengths_from_manifest(lengths: Mapping[str, Mapping[str, Any]], bucket: int) -> dict[str, dict[str, Counts]]:
    """The manifest's bucketed character histograms (each bucket counted at its lower bound)."""
    return {t: {k: {i * bucket: c for i, c in enumerate(per[k]) if c} for k in ("prompt", "answer")}
            for t, per in lengths.items()}


def load_tokenizer_dir(path: Path) -> Any:
    if not path.is_dir():
        raise ConfigError(f"--tokenizer {path}: expected a local tokenizer folder (tokenizer.json / tokenizer_config.json)")
    try:
        from transformers import AutoTokenizer
    except ModuleNotFoundError:
        raise ConfigError("--tokenizer needs transformers (pip install 'robosr[training]')") from None
    return AutoTokenizer.from_pretrained(str(path))


def render_all(lengths: Mapping[str, Mapping[str, Counts]], unit: str) -> str:
    return "".join(render_histogram(f"{t} {k}", per[k], unit) for t, per in sorted(lengths.items())
                   for k in ("prompt", "answer"))


def plot_lengths(lengths: Mapping[str, Mapping[str, Counts]], unit: str, out: Path, *, title: str = "") -> Path:
    """One row of prompt/answer histograms per task type (matplotlib)."""
    try:
        import matplotlib
    except ModuleNotFoundError:
        raise ConfigError("--plot needs matplotlib (pip install 'robosr[bench]')") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    types = sorted(lengths)
    if not types:
        raise ConfigError("no samples to plot")
    fig, axes = plt.subplots(len(types), 2, figsize=(9, 1.9 * len(types) + 0.6), squeeze=False)
    for i, t in enumerate(types):
        for j, k in enumerate(("prompt", "answer")):
            ax = axes[i][j]
            counts = lengths[t][k]
            ax.hist(list(counts), weights=list(counts.values()), bins=30, color="#4c72b0" if k == "prompt" else "#dd8452")
            ax.set_title(f"{t} {k} (n={sum(counts.values())}, max {max(counts, default=0)})", fontsize=8)
            ax.tick_params(labelsize=7)
            if i == len(types) - 1:
                ax.set_xlabel(unit, fontsize=8)
    fig.suptitle(title or f"sample lengths ({unit})", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def show_lengths(directory: Path, manifest_lengths: Mapping[str, Mapping[str, Any]], *, tokenizer: Path | None = None,
                 limit: int | None = None, plot: Path | None = None) -> str:
    """What ``robosr data stats`` prints after the counts (and the PNG it writes with ``--plot``)."""
    from robosr.data.shards import BUCKET, iter_rows

    if tokenizer is not None:
        lengths = token_lengths(iter_rows(directory, ["task_type", "messages"]), load_tokenizer_dir(tokenizer),
                                limit=limit)
        unit = f"tokens, {tokenizer.name}"
        text = render_all(lengths, unit)
    else:
        lengths = char_lengths_from_manifest(manifest_lengths, BUCKET)
        unit = f"characters, {BUCKET}-char buckets"
        text = render_all(lengths, unit) + "(pass --tokenizer DIR for token lengths)\n"
    if plot is not None:
        plot_lengths(lengths, unit, plot, title=f"{directory.name}: sample lengths ({unit})")
        text += f"wrote {plot}\n"
    return text
