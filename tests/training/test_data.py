"""Training rows: the data-engine schema from planner trajectories, Parquet round trip, trl shaping, resume."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from robosr.errors import ConfigError, DataError
from robosr.prompts import END
from robosr.schema.jsonio import loads
from robosr.training.config import DataSpec, TrainSpec, recipe_from_dict
from robosr.training.data import ROW_COLUMNS, resolve_files
from robosr.training.rewards import total_reward
from robosr.world.commands import extract_command


def test_trajectory_rows_follow_the_row_schema(rows: list[dict[str, Any]]) -> None:
    assert rows and all(set(r) == set(ROW_COLUMNS) for r in rows)
    by_traj: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_traj.setdefault(r["trajectory_id"], []).append(r)
        assert r["task_type"] == "next_action" and r["split"] == "train"
        assert [m["role"] for m in r["messages"]] == ["system", "user", "assistant"]
        assert r["messages"][-1]["content"] == r["reference"]
        graph = loads(r["scene_graph"])
        assert r["valid_objects"] == [n.id for n in graph.nodes]
        json.loads(r["meta"])
    for traj in by_traj.values():
        assert traj[-1]["reference"] == f"Action: {END}"  # every trajectory ends with END
        assert all(extract_command(t["reference"]) for t in traj[:-1])
        # the demonstrated action is the best one under the paper's reward; END only at the end
        for t in traj:
            here = total_reward(t["reference"], t["scene_graph"], t["goal"], t["valid_objects"])
            early_end = total_reward("Action: END", t["scene_graph"], t["goal"], t["valid_objects"])
            assert here > early_end or t is traj[-1]
        assert "Done: " in traj[-1]["messages"][1]["content"]  # later prompts list the executed commands


def test_parquet_round_trip_and_shaping(rows: list[dict[str, Any]], parquet: Path, tmp_path: Path) -> None:
    pytest.importorskip("datasets")
    from robosr.training.data import GRPO_COLUMNS, load_rows, to_grpo_prompts, to_prompt_completion, write_rows

    ds = load_rows(str(parquet), DataSpec(train=str(parquet)), GRPO_COLUMNS)
    assert len(ds) == len(rows)
    pc = to_prompt_completion(ds, {"enable_thinking": False})
    assert set(pc.column_names) == {"prompt", "completion", "chat_template_kwargs"}
    assert pc[0]["completion"] == [rows[0]["messages"][-1]] and pc[0]["prompt"] == rows[0]["messages"][:-1]
    gp = to_grpo_prompts(ds)
    assert set(gp.column_names) == {"prompt", "scene_graph", "goal", "valid_objects"}
    assert len(load_rows(str(parquet), DataSpec(train="", max_rows=3), ())) == 3
    with pytest.raises(DataError, match="no rows left"):
        load_rows(str(parquet), DataSpec(train="", task_types=["inverse"]), ())
    with pytest.raises(DataError, match="no rows left"):
        load_rows(str(parquet), DataSpec(train="", split="test"), ())
    # a directory of shards is one dataset
    write_rows(rows[:2], tmp_path / "shards" / "a.parquet")
    write_rows(rows[2:5], tmp_path / "shards" / "sub" / "b.parquet")
    assert len(resolve_files(str(tmp_path / "shards"))) == 2
    assert len(load_rows(str(tmp_path / "shards"), DataSpec(train=""), ())) == 5
    with pytest.raises(DataError, match="lacks column"):
        write_rows([{"sample_id": "x"}], tmp_path / "bad.parquet")


def test_bad_chat_rows_are_named(parquet: Path, tmp_path: Path) -> None:
    pytest.importorskip("datasets")
    import pyarrow as pa
    import pyarrow.parquet as pq

    from robosr.training.data import load_rows, to_prompt_completion

    p = tmp_path / "noanswer.parquet"
    pq.write_table(pa.Table.from_pylist([{"sample_id": "s1", "messages": [{"role": "user", "content": "hi"}]}]), p)
    with pytest.raises(DataError, match="s1"):
        to_prompt_completion(load_rows(str(p), DataSpec(train=""), ("messages",)))


def test_resume_latest(tmp_path: Path) -> None:
    from robosr.training.run import resume_arg

    def recipe(resume: str | None):  # type: ignore[no-untyped-def]
        return recipe_from_dict({"stage": "sft", "model": {"id": "m"}, "data": {"train": "d"},
                                 "train": {"output_dir": str(tmp_path), "resume_from_checkpoint": resume}})

    assert resume_arg(recipe(None)) is None
    assert resume_arg(recipe("latest")) is None  # first launch: nothing to resume yet
    (tmp_path / "checkpoint-10").mkdir()
    assert resume_arg(recipe("latest")) is True
    assert resume_arg(recipe(str(tmp_path / "checkpoint-10"))) == str(tmp_path / "checkpoint-10")
    with pytest.raises(ConfigError, match="not a checkpoint"):
        resume_arg(recipe(str(tmp_path / "checkpoint-99")))
    assert TrainSpec().resume_from_checkpoint is None
