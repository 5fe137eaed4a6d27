"""Training rows: read the data engine's Parquet, check its columns, shape it for trl.

SFT uses *prompt/completion* rows (the chat's last assistant message is the
completion): trl then masks every prompt token (labels ``-100``) with any chat
template, whereas ``assistant_only_loss`` needs ``{% generation %}`` markers that
neither the packaged Qwen3 template nor SmolLM2's has.

:func:`trajectory_rows` turns planner trajectories into rows of the exact data-engine
schema; the tests and the fallback of the CPU demo use it when the data engine
(``robosr.data``) is not installed.
"""

from __future__ import annotations

import glob
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.errors import DataError
from robosr.planning.search import plan
from robosr.prompts import END, robosr_action_answer, robosr_planning_messages
from robosr.schema.jsonio import dumps as graph_dumps
from robosr.tasks.task import Task
from robosr.training.config import DataSpec
from robosr.world.goal_io import goal_dumps
from robosr.world.goals import ground
from robosr.world.model import World

if TYPE_CHECKING:
    from datasets import Dataset

ROW_COLUMNS = ("sample_id", "task_type", "source", "family", "split", "heldout", "trajectory_id", "messages",
               "scene_graph", "goal", "instruction", "valid_objects", "reference", "meta")
SFT_COLUMNS = ("messages",)
GRPO_COLUMNS = ("messages", "scene_graph", "goal", "valid_objects", "task_type")
REWARD_COLUMNS = ("scene_graph", "goal", "valid_objects")


def trajectory_rows(tasks: Iterable[Task], *, split: str = "train", source: str = "planner",
                    max_expansions: int = 50_000) -> list[dict[str, Any]]:
    """``next_action`` rows along each task's optimal plan, ending with an ``END`` row."""
    rows: list[dict[str, Any]] = []
    for task in tasks:
        world = World(task.graph)
        result = plan(world, ground(task.goal, world), max_expansions=max_expansions)
        if not result.solved:
            continue
        goal_json = goal_dumps(task.goal)
        state = world.initial
        history: list[str] = []
        steps = [*result.actions, None]
        for t, action in enumerate(steps):
            graph = world.to_graph(state)
            answer = robosr_action_answer(END if action is None else world.text(action))
            messages = [*robosr_planning_messages(graph, task.instruction, history),
                        {"role": "assistant", "content": answer}]
            rows.append({
                "sample_id": f"{task.id}/t{t}", "task_type": "next_action", "source": source,
                "family": task.family or task.suite, "split": split, "heldout": "none", "trajectory_id": task.id,
                "messages": messages, "scene_graph": graph_dumps(graph), "goal": goal_json,
                "instruction": task.instruction, "valid_objects": [n.id for n in graph.nodes],
                "reference": answer, "meta": json.dumps({"step": t, "plan_length": result.length}),
            })
            if action is not None:
                state = world.apply(state, action).state
                history.append(world.text(action))
    return rows


def write_rows(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Parquet in the data-engine schema (what ``robosr data build`` writes)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    for i, row in enumerate(rows):
        missing = [c for c in ROW_COLUMNS if c not in row]
        if missing:
            raise DataError(f"row {i} ({row.get('sample_id', '?')}) lacks column(s) {missing}")
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    pq.write_table(pa.Table.from_pylist([{c: r[c] for c in ROW_COLUMNS} for r in rows]), tmp)
    tmp.replace(p)
    return p


def resolve_files(spec_path: str, split: str | None = None) -> list[str]:
    """A Parquet file, a directory (all ``*.parquet`` below it) or a glob.

    A data-engine build (``data/{split}-*.parquet``) given with ``split`` yields only that split's files."""
    p = Path(spec_path)
    if p.is_file():
        return [str(p)]
    if p.is_dir() and split and (p / "data").is_dir() and any((p / "data").glob("*-[0-9]*.parquet")):
        files = sorted(str(f) for f in (p / "data").glob(f"{split}-*.parquet"))
        if not files:
            raise DataError(f"data path {spec_path!r} has no {split!r} split (data/{split}-*.parquet)")
        return files
    if p.is_dir():
        files = sorted(str(f) for f in p.rglob("*.parquet") if not any(x.startswith(".") for x in f.relative_to(p).parts))
    else:
        files = sorted(glob.glob(spec_path, recursive=True))
    if not files:
        raise DataError(f"data path {spec_path!r} names no Parquet file (file, directory or glob expected)")
    return files


def _check_columns(names: Sequence[str], needed: Sequence[str], where: str) -> None:
    missing = [c for c in needed if c not in names]
    if missing:
        raise DataError(f"{where}: missing column(s) {missing}; has {list(names)}")


def load_rows(path: str, spec: DataSpec, needed: Sequence[str], *, split: str | None = None) -> Dataset:
    """Rows of the data-engine Parquet filtered by split and task types, columns checked."""
    from datasets import Dataset

    want_split = spec.split if split is None else split
    files = resolve_files(path, want_split)
    ds = Dataset.from_parquet(files if len(files) > 1 else files[0])
    assert isinstance(ds, Dataset)
    _check_columns(ds.column_names, needed, path)
    if "split" in ds.column_names and want_split:
        ds = ds.filter(lambda r: r["split"] == want_split)
    if spec.task_types:
        _check_columns(ds.column_names, ("task_type",), path)
        types = set(spec.task_types)
        ds = ds.filter(lambda r: r["task_type"] in types)
    if spec.max_rows is not None:
        ds = ds.select(range(min(spec.max_rows, len(ds))))
    if len(ds) == 0:
        raise DataError(f"{path}: no rows left for split {want_split!r} and task types {spec.task_types or 'all'}")
    return ds


def _split_messages(messages: Sequence[dict[str, str]], sample: str) -> tuple[list[dict[str, str]], dict[str, str]]:
    if not messages or messages[-1].get("role") != "assistant":
        raise DataError(f"sample {sample!r}: the last message must be the assistant answer")
    return [dict(m) for m in messages[:-1]], dict(messages[-1])


def to_prompt_completion(ds: Dataset, chat_template_kwargs: dict[str, Any] | None = None) -> Dataset:
    """Chat rows -> conversational prompt/completion rows (loss on the completion only).

    ``chat_template_kwargs`` go into a per-row column, where trl's SFT looks for them."""

    def conv(row: dict[str, Any]) -> dict[str, Any]:
        prompt, answer = _split_messages(row["messages"], str(row.get("sample_id", "?")))
        out: dict[str, Any] = {"prompt": prompt, "completion": [answer]}
        if chat_template_kwargs:
            out["chat_template_kwargs"] = dict(chat_template_kwargs)
        return out

    return ds.map(conv, remove_columns=ds.column_names)


def to_grpo_prompts(ds: Dataset) -> Dataset:
    """``next_action`` rows -> prompt + the reward's metadata columns (the answer is not shown)."""
    ds = ds.filter(lambda r: r["task_type"] == "next_action")
    if len(ds) == 0:
        raise DataError("GRPO needs next_action rows; the dataset has none")

    def conv(row: dict[str, Any]) -> dict[str, Any]:
        prompt, _ = _split_messages(row["messages"], str(row.get("sample_id", "?")))
        return {"prompt": prompt}

    keep = set(REWARD_COLUMNS)
    return ds.map(conv, remove_columns=[c for c in ds.column_names if c not in keep])


def row_texts(ds: Dataset) -> Iterable[str]:
    """All message contents (the corpus a tiny tokenizer is trained on)."""
    for row in ds:
        assert isinstance(row, dict)
        for m in row["messages"]:
            yield m["content"]
