"""The round-based batch protocol: export -> replies -> import ... gives the table of a live run."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from robosr.agents.base import Observation
from robosr.agents.interpreter.agent import InterpreterConfig
from robosr.agents.llm import LLMAgent
from robosr.bench.batch import PendingReply, replay_episode
from robosr.bench.records import Mode
from robosr.cli.main import main
from robosr.errors import ConfigError
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

_GRAPH = re.compile(r"Current scene graph: (\{.*\})", re.S)
_QUERY = " and user query is "


def responder(messages: list[dict[str, Any]], *, blunder: bool = False) -> str:
    """A deterministic model: the interpreter's reply to the scene and query in the reference prompt.
    With ``blunder``, the first turn of each episode names an object that does not exist."""
    doc = json.loads(_GRAPH.search(messages[1]["content"]).group(1))  # type: ignore[union-attr]
    instruction = messages[2]["content"].removeprefix(_QUERY)
    if blunder and len(messages) == 3 and "previous action" not in messages[1]["content"]:
        return "Action: move ghost_cube into blue_box"
    graph = from_wire(doc["nodes"], doc["edges"])
    agent = InterpreterConfig().build()
    agent.reset(instruction, graph)
    return agent.act(Observation("t", instruction, graph, 0, "reference"))


def _strip(doc: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in doc.items() if k not in ("timing", "provenance")}


def _episodes(path: Path) -> list[dict[str, Any]]:
    timing = ("seconds", "agent_seconds", "scoring_seconds")
    return [{k: v for k, v in json.loads(ln).items() if k not in timing} for ln in path.read_text().splitlines()]


@pytest.mark.parametrize(("mode", "blunder", "profile"), [("reference", False, "gsr"), ("feedback", True, "robosr"),
                                                     ("perturb", True, "gsr")])
def test_rounds_equal_a_live_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                                 mode: str, blunder: bool, profile: str) -> None:
    flags = ["--agent", "llm", "-O", "model=scripted", "--mode", mode, "--profile", profile, "--seed", "2"]
    live = tmp_path / "live"
    with monkeypatch.context() as m:
        m.setattr(LLMAgent, "complete", lambda self, msgs: responder(msgs, blunder=blunder))
        assert main(["bench", "gsr", *flags, "--out", str(live), "--no-plots"]) == 0
    capsys.readouterr()
    batch = tmp_path / "batch"
    assert main(["bench", "export", *flags, "--out", str(batch)]) == 0
    assert "round 1: 9 open episode(s)" in capsys.readouterr().out
    rounds = 0
    while not (batch / "summary.json").exists():
        rounds += 1
        req = batch / f"requests-{rounds:02d}.jsonl"
        lines = [json.loads(ln) for ln in req.read_text().splitlines()]
        assert {ln["url"] for ln in lines} == {"/v1/chat/completions"}
        assert all(ln["body"]["model"] == "scripted" and ln["body"]["temperature"] == 1.0 for ln in lines)
        replies = tmp_path / f"replies-{rounds}.jsonl"
        replies.write_text("".join(json.dumps({"custom_id": ln["custom_id"],
                                               "reply": responder(ln["body"]["messages"], blunder=blunder)}) + "\n"
                                   for ln in lines))
        assert main(["bench", "import", str(batch), str(replies), "--no-plots"]) == 0
        assert rounds < 40
    out = capsys.readouterr().out
    assert f"all 9 episodes ended after round {rounds + 1}" in out and "| llm:scripted" in out
    assert rounds >= 3
    got, want = (json.loads((d / "summary.json").read_text()) for d in (batch, live))
    assert _strip(got) == _strip(want)
    def by_id(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:  # the batch writes episodes as they end
        return sorted(rows, key=lambda r: r["task_id"])

    assert by_id(_episodes(batch / "episodes.jsonl")) == by_id(_episodes(live / "episodes.jsonl"))
    assert (batch / "table.md").read_text() == (live / "table.md").read_text()
    # the finished folder is a run folder: bench gsr resumes it without redoing anything
    before = (batch / "episodes.jsonl").read_text()
    assert main(["bench", "gsr", *flags, "--out", str(batch), "--no-plots"]) == 0
    assert (batch / "episodes.jsonl").read_text() == before


def test_import_formats_partial_rounds_and_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    batch = tmp_path / "b"
    assert main(["bench", "export", "--agent", "llm", "-O", "model=m", "-O", "temperature=0", "--out", str(batch)]) == 0
    lines = [json.loads(ln) for ln in (batch / "requests-01.jsonl").read_text().splitlines()]
    assert len(lines) == 9 and lines[0]["body"]["temperature"] == 0.0
    assert lines[0]["body"]["messages"][0]["role"] == "system"
    first, second = lines[0], lines[1]
    # OpenAI Batch API output for one request; the other eight stay pending
    out1 = tmp_path / "out1.jsonl"
    out1.write_text(json.dumps({"id": "r1", "custom_id": first["custom_id"], "error": None, "response": {
        "status_code": 200, "body": {"choices": [{"message": {"role": "assistant", "content": "Action: END"}}],
                                     "usage": {"prompt_tokens": 812, "completion_tokens": 5, "total_tokens": 817}}}})
        + "\n")
    assert main(["bench", "import", str(batch), str(out1), "--no-plots"]) == 0
    text = capsys.readouterr().out
    assert "round 2: 8 open episode(s), 1/9 ended, 1 new replies" in text
    ended = json.loads((batch / "episodes.jsonl").read_text())
    assert ended["steps"][0]["usage"] == {"prompt_tokens": 812, "completion_tokens": 5}  # as a live call records it
    assert main(["bench", "import", str(batch), str(out1), "--no-plots"]) == 0  # the same file again: harmless
    assert "round 2: 8 open episode(s), 1/9 ended" in capsys.readouterr().out
    bad = tmp_path / "bad.jsonl"
    bad.write_text(json.dumps({"custom_id": first["custom_id"], "reply": "Action: move a in b"}) + "\n")
    assert main(["bench", "import", str(batch), str(bad)]) == 2
    assert "already answered with another reply" in capsys.readouterr().err
    bad.write_text(json.dumps({"custom_id": "nobody::0", "reply": "x"}) + "\n")
    assert main(["bench", "import", str(batch), str(bad)]) == 2
    assert "not a pending request" in capsys.readouterr().err
    bad.write_text(json.dumps({"custom_id": second["custom_id"], "reply": "x", "extra": 1}) + "\n")
    assert main(["bench", "import", str(batch), str(bad)]) == 2
    assert "unknown key(s) ['extra']" in capsys.readouterr().err
    bad.write_text(json.dumps({"custom_id": second["custom_id"], "response": {"status_code": 429, "body": {}},
                               "error": None}) + "\n")
    assert main(["bench", "import", str(batch), str(bad)]) == 2
    assert "HTTP 429; regenerate it" in capsys.readouterr().err
    # a reply line torn by a crash is dropped; importing the file again restores it
    with (batch / "replies.jsonl").open("a") as f:
        f.write('{"custom_id": "' + second["custom_id"] + '", "rep')
    assert main(["bench", "import", str(batch), str(out1), "--no-plots"]) == 0
    assert "8 open episode(s)" in capsys.readouterr().out
    assert (batch / "replies.jsonl").read_text().count("\n") == 1
    # re-exporting with the same flags resumes; other flags are refused
    assert main(["bench", "export", "--agent", "llm", "-O", "model=m", "-O", "temperature=0", "--out", str(batch)]) == 0
    assert "8 open episode(s)" in capsys.readouterr().out
    assert main(["bench", "export", "--agent", "llm", "-O", "model=other", "--out", str(batch)]) == 2
    assert "different configuration" in capsys.readouterr().err
    assert main(["bench", "export", "--agent", "planner", "--out", str(tmp_path / "p")]) == 2
    assert "has no complete(messages) method" in capsys.readouterr().err


def test_replay_raises_pending_past_the_replies() -> None:
    from robosr.agents.llm import LLMConfig
    from robosr.agents.planner import PlannerConfig

    task = load_gsr_tasks(sample_configs_path())[0]
    agent = LLMConfig(model="m").build()
    kw: dict[str, Any] = {"mode": Mode.REFERENCE, "seed": 0, "max_steps": 14, "instruction": None,
                          "perturb_probability": 0.3}
    res = replay_episode(task, agent, [], **kw)
    assert getattr(res, "call", None) == 0 and getattr(res, "custom_id", None) == f"{task.id}::0"
    assert "complete" not in vars(agent)  # the replay is removed again
    res = replay_episode(task, agent, ["Action: END"], **kw)  # one reply ends the episode
    assert getattr(res, "end_reason", None) is not None and res.steps[-1].reply == "Action: END"  # type: ignore[union-attr]
    assert issubclass(PendingReply, BaseException) and not issubclass(PendingReply, Exception)
    with pytest.raises(ConfigError, match="no complete"):
        replay_episode(task, PlannerConfig().build(), [], **kw)
