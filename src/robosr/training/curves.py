"""Training curves as a PNG next to the TensorBoard logs: loss, eval loss, rewards, learning rate.

Drawn from the Trainer's ``log_history`` (``trainer_state.json`` in the output
folder), so it works after the fact on any finished or interrupted run
(``checkpoint-*/trainer_state.json``) and needs no TensorBoard to read.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError

CURVES_FILE = "curves.png"
REWARD_CURVE_FILE = "reward_curve.json"
NO_MATPLOTLIB = "matplotlib is not installed: no curves.png (pip install 'robosr[bench]')"


def series(history: Sequence[Mapping[str, Any]]) -> dict[str, tuple[list[int], list[float]]]:
    """``{key: (steps, values)}`` for every numeric logged key worth plotting."""
    skip = {"step", "epoch", "total_flos", "train_runtime", "train_samples_per_second", "train_steps_per_second",
            "eval_runtime", "eval_samples_per_second", "eval_steps_per_second"}
    out: dict[str, tuple[list[int], list[float]]] = {}
    for h in history:
        step = h.get("step")
        if not isinstance(step, int):
            continue
        for k, v in h.items():
            if k in skip or isinstance(v, bool) or not isinstance(v, int | float):
                continue
            xs, ys = out.setdefault(k, ([], []))
            xs.append(step)
            ys.append(float(v))
    if "train_loss" in out and len(out["train_loss"][0]) <= 1:  # the end-of-training mean, not a curve
        del out["train_loss"]
    return out


def _panels(keys: Sequence[str]) -> list[tuple[str, list[str]]]:
    loss = [k for k in keys if k in ("loss", "eval_loss")]
    reward = sorted(k for k in keys if k in ("reward", "eval_reward") or (k.startswith("rewards/") and k.endswith("/mean")))
    lr = [k for k in keys if k == "learning_rate"]
    grad = [k for k in keys if k == "grad_norm"]
    return [(name, ks) for name, ks in (("loss", loss), ("reward", reward), ("learning rate", lr),
                                        ("grad norm", grad)) if ks]


def plot_history(history: Sequence[Mapping[str, Any]], out: Path, *, title: str = "") -> Path | None:
    """Write the curves PNG; ``None`` when nothing numeric was logged."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    data = series(history)
    panels = _panels(list(data))
    if not panels:
        return None
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.2), squeeze=False)
    for ax, (name, keys) in zip(axes[0], panels):
        for k in keys:
            xs, ys = data[k]
            ax.plot(xs, ys, marker="." if len(xs) < 30 else None, label=k)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("step", fontsize=8)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.tick_params(labelsize=7)
        if len(keys) > 1:
            ax.legend(fontsize=7, frameon=False)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _state_file(output_dir: Path) -> Path | None:
    direct = output_dir / "trainer_state.json"
    if direct.is_file():
        return direct
    ckpts = sorted(output_dir.glob("checkpoint-*/trainer_state.json"),
                   key=lambda p: int(p.parent.name.split("-")[-1]) if p.parent.name.split("-")[-1].isdigit() else -1)
    return ckpts[-1] if ckpts else None


def write_curves(output_dir: str | Path, *, stage: str = "") -> tuple[str, ...]:
    """``OUTPUT_DIR/curves.png`` from the run's ``trainer_state.json``; returns one-line notes for the report."""
    out = Path(output_dir)
    state = _state_file(out)
    if state is None:
        raise ConfigError(f"{out} has no trainer_state.json (nor checkpoint-*/trainer_state.json)")
    try:
        history = json.loads(state.read_text(encoding="utf-8"))["log_history"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ConfigError(f"{state} is not a Trainer state file ({exc})") from None
    try:
        import matplotlib  # noqa: F401
    except ModuleNotFoundError:
        return (NO_MATPLOTLIB,)
    title = f"{stage + ': ' if stage else ''}{out.name} ({len(history)} log entries)"
    path = plot_history(history, out / CURVES_FILE, title=title)
    return (f"curves: {path}",) if path else ("curves: nothing numeric was logged",)


def reward_curve(history: Sequence[Mapping[str, Any]]) -> list[dict[str, float | int]]:
    """Per logged GRPO step: mean reward, its standard deviation within groups, the share of groups
    whose rewards were all equal (no gradient), and each reward function's mean."""
    out: list[dict[str, float | int]] = []
    for h in history:
        if not isinstance(h.get("step"), int) or "reward" not in h:
            continue
        row: dict[str, float | int] = {"step": h["step"], "reward": float(h["reward"])}
        for k in ("reward_std", "frac_reward_zero_std"):
            if isinstance(h.get(k), int | float):
                row[k] = float(h[k])
        for k, v in h.items():
            if k.startswith("rewards/") and k.endswith("/mean") and isinstance(v, int | float):
                row[k.removeprefix("rewards/").removesuffix("/mean")] = float(v)
        out.append(row)
    return out


def write_reward_curve(output_dir: str | Path, history: Sequence[Mapping[str, Any]]) -> Path:
    """``reward_curve.json`` in the run folder (the figures behind the reward panel of curves.png)."""
    from robosr.fsio import atomic_write_json

    path = Path(output_dir) / REWARD_CURVE_FILE
    atomic_write_json(path, {"format": "robosr.reward_curve", "version": 1, "steps": reward_curve(history)})
    return path
