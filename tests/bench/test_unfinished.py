"""Infrastructure accounting (issue 10): episodes cut by the machinery are unfinished, not scored,
re-run on resume, reported separately (TP over finished and over all) and make the CLI exit non-zero;
a rejected request stops the run; no secret reaches a run file; 'no command' vs 'grammar'."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any, ClassVar

import pytest

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.bench.metrics import Failure, aggregate, failure_category, token_totals, unreadable_category
from robosr.bench.parallel import EPISODES, load_episodes
from robosr.bench.records import EndReason, StepStatus
from robosr.bench.runner import run_benchmark, run_episode
from robosr.cli.main import main
from robosr.errors import EndpointConfigError, InfrastructureError
from robosr.schema.graph import SceneGraph
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

SAMPLE = load_gsr_tasks(sample_configs_path())


@dataclass(frozen=True)
class FlakyConfig(AgentConfig):
    """Replies END, except for the task ids listed in ``fail_file`` (InfrastructureError) or, with
    ``reject``, for every task (EndpointConfigError)."""

    name: ClassVar[str] = "test_flaky"
    fail_file: str = ""
    reject: bool = False

    def build(self) -> FlakyAgent:
        return FlakyAgent(self)


class FlakyAgent:
    name = "test_flaky"
    privileged = False

    def __init__(self, config: FlakyConfig) -> None:
        self.config = config

    def reset(self, instruction: str, graph: SceneGraph, task: Any = None) -> None:
        pass

    def act(self, obs: Observation) -> str:
        if self.config.reject:
            raise EndpointConfigError("HTTP 401 from http://h/v1: bad key (check the API key)")
        failing = Path(self.config.fail_file).read_text().split() if self.config.fail_file else []
        if obs.task_id in failing:
            raise InfrastructureError("HTTP 503 from http://h/v1: overloaded (gave up after 4 attempts)")
        return "Action: END"


if "test_flaky" not in AGENTS:
    AGENTS.add("test_flaky", FlakyConfig)


def test_unfinished_episodes_are_not_scored_and_are_rerun_on_resume(tmp_path: Path) -> None:
    fail = tmp_path / "fail.txt"
    fail.write_text(f"{SAMPLE[1].id}\n{SAMPLE[3].id}\n")
    out = tmp_path / "run"
    s = run_benchmark(SAMPLE[:5], "test_flaky", {"fail_file": str(fail)}, out_dir=out)
    ep = s["episodes"]
    assert (ep["total"], ep["finished"], ep["unfinished"], ep["infrastructure"]) == (5, 3, 2, 2)
    assert sorted(ep["unfinished_ids"]) == sorted([SAMPLE[1].id, SAMPLE[3].id])
    o = s["overall"]
    assert o["n"] == 3 and o["infrastructure"] == 2 and o["failures"]["agent_error"] == 0
    finished = [r for r in load_episodes(out / EPISODES) if r.end_reason is not EndReason.INFRASTRUCTURE]
    tp = sum(r.official_progress for r in finished)
    assert o["task_progress"] == pytest.approx(tp / 3, abs=1e-3) and o["task_progress_all"] == pytest.approx(tp / 5,
                                                                                                          abs=1e-3)
    assert "incomplete: 2 of 5 episodes unfinished" in (out / "table.md").read_text()
    fail.write_text("")  # the endpoint is back: the same command resumes only the two
    s2 = run_benchmark(SAMPLE[:5], "test_flaky", {"fail_file": str(fail)}, out_dir=out)
    assert s2["episodes"]["unfinished"] == 0 and s2["overall"]["n"] == 5
    assert len(load_episodes(out / EPISODES)) == 7  # 5 + the 2 re-runs appended
    assert "incomplete" not in (out / "table.md").read_text()


def test_a_dead_endpoint_stops_the_run_early(tmp_path: Path) -> None:
    fail = tmp_path / "fail.txt"
    fail.write_text("\n".join(t.id for t in SAMPLE))
    s = run_benchmark(SAMPLE, "test_flaky", {"fail_file": str(fail)}, out_dir=tmp_path / "run")
    ep = s["episodes"]
    assert (ep["infrastructure"], ep["not_attempted"], ep["unfinished"], ep["finished"]) == (3, 6, 9, 0)
    assert ep["stopped"].startswith("stopped after 3 consecutive episodes failed on infrastructure")
    assert s["overall"]["n"] == 0 and s["overall"]["task_progress_all"] == 0.0


def test_a_rejected_request_stops_the_run_with_one_line(tmp_path: Path) -> None:
    with pytest.raises(EndpointConfigError, match=r"HTTP 401 .*the run stopped \(0 finished") as info:
        run_benchmark(SAMPLE[:3], "test_flaky", {"reject": True}, out_dir=tmp_path)
    assert "\n" not in str(info.value)


def test_cli_exit_codes_for_unfinished_and_rejected_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.agents.fake_openai import FakeServer, Reply

    pytest.importorskip("openai")
    down = FakeServer(lambda body, n: Reply(503, {"error": "down"}))
    bad = FakeServer(lambda body, n: Reply(401, {"error": {"message": "invalid key"}}))
    try:
        args = ["bench", "gsr", "--agent", "llm", "-O", "model=m", "-O", "retries=0", "--no-plots"]
        assert main([*args, "-O", f"base_url={down.url}", "--out", str(tmp_path / "down")]) == 3
        err = capsys.readouterr().err
        assert "stopped after 3 consecutive episodes" in err and "incomplete: 9 of 9 episodes unfinished" in err
        assert main([*args, "-O", f"base_url={bad.url}", "--out", str(tmp_path / "bad")]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: HTTP 401 from") and "invalid key" in err and len(err.splitlines()) == 1
    finally:
        down.close()
        bad.close()


def test_no_secret_reaches_a_run_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tests.agents.fake_openai import FakeServer, Reply

    pytest.importorskip("openai")
    monkeypatch.setenv("ROBOSR_TEST_KEY", "opaque-key-7f3a9c")
    server = FakeServer(lambda body, n: Reply(500, {"error": "boom", "echo": server.requests[-1][1]}))
    try:
        host = server.url.split("://", 1)[1]
        url = f"http://alice:hunter2pw@{host}?token=tok9secret"
        run_benchmark(SAMPLE[:2], "llm", {"model": "m", "base_url": url, "api_key_env": "ROBOSR_TEST_KEY",
                                          "retries": 0}, out_dir=tmp_path)
    finally:
        server.close()
    assert server.requests and "tok9secret" in server.requests[0][0]  # the secrets were really sent
    for f in tmp_path.iterdir():
        text = f.read_text()
        for secret in ("opaque-key-7f3a9c", "hunter2pw", "tok9secret", "alice:"):
            assert secret not in text, (f.name, secret)
    assert "[REDACTED]" in (tmp_path / "run.json").read_text()


def test_no_command_versus_a_command_outside_the_grammar() -> None:
    assert unreadable_category("I think we are done here") is Failure.FORMAT
    assert unreadable_category("Action: END") is Failure.FORMAT
    assert unreadable_category("move all red_cubes into blue_box") is Failure.GRAMMAR
    assert unreadable_category("Reasoning: ...\nAction: pick up the red cube") is Failure.GRAMMAR
    assert unreadable_category("1. Move the cube to the box") is Failure.GRAMMAR
    rec = run_episode(SAMPLE[0], _Fixed("Action: move all red_cubes into blue_box"))
    assert rec.end_reason is EndReason.UNPARSEABLE and failure_category(rec) is Failure.GRAMMAR
    rec2 = run_episode(SAMPLE[0], _Fixed("hmm"))
    assert failure_category(rec2) is Failure.FORMAT
    agg = aggregate([rec, rec2, replace(rec, end_reason=EndReason.INFRASTRUCTURE, error="x")])
    assert agg["n"] == 2 and agg["infrastructure"] == 1 and agg["failures"]["grammar"] == 1
    assert agg["failures"]["format"] == 1 and "grammar" not in agg["refusals"]


def test_token_totals_sum_what_the_steps_report() -> None:
    rec = run_episode(SAMPLE[0], _Fixed("Action: END"))
    assert token_totals([rec]) is None
    fake = SimpleNamespace(steps=[SimpleNamespace(usage={"prompt_tokens": 7, "completion_tokens": 2}),
                                  SimpleNamespace(usage=None),
                                  SimpleNamespace(usage=SimpleNamespace(prompt_tokens=3, completion_tokens=1))])
    assert token_totals([fake]) == {"prompt_tokens": 10, "completion_tokens": 3, "turns": 2}  # type: ignore[list-item]
    assert rec.steps[0].status is StepStatus.END


class _Fixed:
    name = "fixed"
    privileged = False

    def __init__(self, reply: str) -> None:
        self.reply = reply

    def reset(self, instruction: str, graph: SceneGraph, task: Any = None) -> None:
        pass

    def act(self, obs: Observation) -> str:
        return self.reply


def test_summary_records_the_llm_preset_and_label(tmp_path: Path) -> None:
    from tests.agents.fake_openai import FakeServer, sse

    pytest.importorskip("openai")
    server = FakeServer(lambda body, n: sse("Action: END"))
    try:
        s = run_benchmark(SAMPLE[:1], "llm", {"model": "qwen3-8b", "base_url": server.url}, out_dir=tmp_path)
    finally:
        server.close()
    assert s["label"] == "llm:qwen3-8b (reference, gsr)"
    st = s["agent_settings"]
    assert st["sampling"] == "gsr" and st["paper_comparable"] is True
    assert st["sampling_values"] == {"temperature": 1.0, "top_p": 0.9, "top_k": 5, "max_tokens": 2048,
                                     "thinking": False}
    assert json.loads((tmp_path / "summary.json").read_text())["agent_settings"] == st


def test_resume_continues_from_the_failed_turn_exactly(tmp_path: Path) -> None:
    from tests.agents.fake_openai import FakeServer, Reply, planner_backend

    pytest.importorskip("openai")
    task = next(t for t in SAMPLE if t.number == 61)  # a 3+-step plan
    plan = planner_backend(task)
    down = {"on": True}

    def respond(body: dict[str, Any], n: int) -> Reply:
        if n == 3 and down["on"]:
            return Reply(503, {"error": "overloaded"})
        return plan(body, n)

    server = FakeServer(respond)
    options = {"model": "m", "base_url": server.url, "retries": 0}
    try:
        s1 = run_benchmark([task], "llm", options, out_dir=tmp_path / "run")
        first = load_episodes(tmp_path / "run" / EPISODES)[-1]
        assert s1["episodes"]["unfinished"] == 1 and len(first.steps) == 3
        assert [s.status for s in first.steps] == [StepStatus.EXECUTED, StepStatus.EXECUTED, StepStatus.ERROR]
        down["on"] = False
        asked = len(server.requests)
        s2 = run_benchmark([task], "llm", options, out_dir=tmp_path / "run")
        resumed = load_episodes(tmp_path / "run" / EPISODES)[-1]
        # only the failed turn and the ones after it were asked again, from the recorded observation
        assert len(server.requests) - asked == len(resumed.steps) - 2
        again = server.requests[asked][2]["messages"][1]["content"]
        assert again == server.requests[2][2]["messages"][1]["content"]
        assert resumed.steps[:2] == first.steps[:2] and resumed.official_success
        assert s2["episodes"]["unfinished"] == 0
        fresh = run_benchmark([task], "llm", options, out_dir=tmp_path / "fresh")
        ref = load_episodes(tmp_path / "fresh" / EPISODES)[-1]
        assert [(s.command, s.status) for s in ref.steps] == [(s.command, s.status) for s in resumed.steps]
        assert fresh["overall"]["task_progress"] == s2["overall"]["task_progress"]
    finally:
        server.close()
