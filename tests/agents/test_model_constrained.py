"""Constrained decoding of the per-step ``model`` agent, on a tiny randomly initialised model.

A random model writes noise; under the command grammar every reply -- greedy or sampled, one at a time
or batched -- is still ``Action: END`` or one canonical command naming observed objects in their role.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("torch")
pytest.importorskip("transformers")
pytest.importorskip("llguidance")

from robosr.agents.base import Observation, build_agent
from robosr.agents.model import ModelAgent, normalise_reply
from robosr.lm.commands import command_roles
from robosr.prompts import robosr_planning_messages
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.commands import Verb, extract_command, parse_command

TASKS = load_gsr_tasks(sample_configs_path())


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> str:
    from robosr.lm.models import build_tiny_qwen3, train_tiny_tokenizer

    d = tmp_path_factory.mktemp("tiny_step_model")
    texts = [m["content"] for t in TASKS for m in robosr_planning_messages(t.graph, t.instruction)]
    tok = train_tiny_tokenizer(texts, d / "tok", vocab_size=600)
    return str(build_tiny_qwen3(tok, d / "base", layers=1, hidden=32, intermediate=64))


def _model(**options: Any) -> ModelAgent:
    agent = build_agent("model", **options)
    assert isinstance(agent, ModelAgent)
    return agent


def _observations() -> list[Observation]:
    return [Observation(t.id, t.instruction, t.graph, 0, "reference") for t in TASKS]


def _grounded(reply: str, obs: Observation) -> str:
    """``end`` or the verb of the reply's command, asserting its names fill their roles in the scene."""
    lines = reply.splitlines()
    assert lines[-1].startswith("Action: ") and len(lines) <= 2, reply
    assert len(lines) == 1 or lines[0].startswith("Reasoning: "), reply
    if lines[-1] == "Action: END":
        return "end"
    text = extract_command(reply)
    assert text is not None, reply
    cmd = parse_command(text)
    roles = command_roles(obs.graph)
    if cmd.verb is Verb.MOVE:
        assert cmd.obj in roles.movable and cmd.target in roles.targets + roles.tables, reply
    else:
        assert cmd.obj in roles.openable, reply
    return cmd.verb.value


def test_constrained_replies_always_parse_and_name_the_scene(tiny: str) -> None:
    import torch

    obs = _observations()
    verbs: list[str] = []
    for temperature in (0.0, 1.5):
        agent = _model(model_path=tiny, max_new_tokens=40, temperature=temperature, batch_size=4, reasoning_tokens=8)
        for seed in range(3 if temperature else 1):
            torch.manual_seed(seed)
            replies = agent.act_batch(obs, [() for _ in obs])
            verbs += [_grounded(r, o) for r, o in zip(replies, obs)]
        torch.manual_seed(0)
        verbs.append(_grounded(agent.act(obs[5]), obs[5]))  # one at a time: the same grammar
    assert len(verbs) == 9 * 4 + 2
    assert "move" in verbs or "open" in verbs or "close" in verbs  # not just END: the slots were filled


def test_unconstrained_replies_can_be_garbage(tiny: str) -> None:
    import torch

    obs = _observations()
    agent = _model(model_path=tiny, max_new_tokens=40, temperature=1.5, constrained=False)
    torch.manual_seed(0)
    replies = agent.act_batch(obs, [() for _ in obs])
    garbage = [r for r in replies if extract_command(r) is None and not r.endswith("Action: END")]
    assert garbage and all(normalise_reply(r) == r for r in garbage)


def test_decoding_is_recorded_in_the_run(tiny: str, tmp_path: Path) -> None:
    from robosr.bench.records import StepStatus
    from robosr.bench.runner import run_benchmark
    from robosr.textio import load_json

    options = {"model_path": tiny, "max_new_tokens": 32, "temperature": 1.5, "reasoning_tokens": 4}
    summary = run_benchmark(TASKS[:3], "model", options, mode="feedback", out_dir=tmp_path / "c", max_steps=3)
    assert summary["agent_settings"]["decoding"] == "constrained" and summary["label"] == "model:constrained"
    assert load_json(tmp_path / "c" / "run.json")["options"]["constrained"] is True
    from robosr.bench.parallel import load_episodes

    steps = [s for r in load_episodes(tmp_path / "c" / "episodes.jsonl") for s in r.steps]
    assert steps and not any(s.status is StepStatus.UNPARSEABLE for s in steps)
    free = run_benchmark(TASKS[:1], "model", {**options, "constrained": False}, mode="feedback",
                         out_dir=tmp_path / "f", max_steps=2)
    assert free["agent_settings"]["decoding"] == "free" and free["label"] == "model:free"
