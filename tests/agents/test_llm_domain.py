"""The ``llm`` agent on declarative-domain tasks (``robosr bench domain --agent llm``), against a real
local OpenAI-compatible server scripted as a planner: the domain's vocabulary reaches the prompt,
the reply is read with the domain's command parser, a refusal comes back with its domain reason."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest

from robosr.cli.main import main
from robosr.domains import load_domain, load_tasks, shipped_tasks
from tests.agents.fake_openai import FakeServer, domain_planner_backend

pytest.importorskip("openai")


@pytest.fixture
def household_server() -> Iterator[FakeServer]:
    domain = load_domain("household")
    tasks = load_tasks(shipped_tasks("household"), domain)
    lid = next(t for t in tasks if t.id == "household/lid_box")
    server = FakeServer(domain_planner_backend(domain, tasks, wrong_first={lid.instruction: "put red_cube in lid_box"}))
    yield server
    server.close()


def test_llm_completes_the_household_demos_through_bench_domain(household_server: FakeServer, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "llm"
    assert main(["bench", "domain", "--domain", "household", "--agent", "llm", "-O", f"base_url={household_server.url}",
                 "-O", "model=scripted", "-O", "api_key_env=ROBOSR_TEST_NO_KEY", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["agent"] == "llm" and summary["profile"] == "domain:household"
    assert summary["overall"]["n"] == 6 and summary["overall"]["success_rate"] == 1.0
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    lid = next(r for r in records if r["task_id"] == "household/lid_box")
    first = lid["steps"][0]
    assert first["status"] == "refused" and first["command"] == "put red_cube in lid_box"
    assert first["reason"] == "target_closed" and first["message"] == "'lid_box' is closed; open it first"
    assert [s["status"] for s in lid["steps"][1:]] == ["executed"] * 3 + ["end"]
    bodies = [b for _, _, b in household_server.requests]
    system = bodies[0]["messages"][0]["content"]
    assert "household domain" in system and "'put|move|place X next to Y'" in system and "target_closed" in system
    # the refused reply is shown back as the model's own turn, then the domain's reason
    after = next(b["messages"] for b in bodies if any("was not executed: 'lid_box' is closed" in m["content"]
                                                       for m in b["messages"]))
    assert after[-2] == {"role": "assistant", "content": "Action: put red_cube in lid_box"}
    coffee = next(r for r in records if r["task_id"] == "household/coffee")
    assert [s["command"] for s in coffee["steps"][:-1]] == ["press coffee_machine/button", "grasp carafe/handle",
                                                            "pour carafe into white_mug"]
    assert "white_mug[filled]" in coffee["final_nodes"]
    assert len(bodies) == sum(len(r["steps"]) for r in records)  # one request per turn, none retried


def test_model_agent_renders_the_domain_prompt() -> None:
    from robosr.agents.base import Observation
    from robosr.agents.model import Backend, ModelAgent, ModelAgentConfig

    domain = load_domain("household")
    task = next(t for t in load_tasks(shipped_tasks("household"), domain) if t.id == "household/coffee")
    agent = ModelAgent.__new__(ModelAgent)  # no weights: only the prompt is checked
    agent.config, agent.backend, agent._history = ModelAgentConfig(model_path="x"), Backend.TRANSFORMERS, []
    obs = Observation(task.id, task.instruction, task.world(domain).to_graph(task.world(domain).initial), 0,
                      "feedback", profile=domain.profile)
    msgs = agent.messages(obs)
    assert "pour" in msgs[0]["content"] and "Task: make me a coffee in the white mug" in msgs[1]["content"]
    assert "coffee_machine/button part_of coffee_machine" in msgs[1]["content"]
