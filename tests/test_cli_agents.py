"""``robosr agents``: every registered agent with its options, defaults and meanings."""

from __future__ import annotations

import pytest

from robosr.cli.main import main


def test_agents_lists_every_agent_and_the_llm_options(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["agents"]) == 0
    out = capsys.readouterr().out
    for name in ("planner (privileged", "interpreter", "llm", "random"):
        assert name in out
    assert main(["agents", "llm"]) == 0
    out = capsys.readouterr().out
    assert "-O sampling: str = 'gsr'  # preset: gsr (paper-comparable), local, api, none" in out
    assert "-O deadline: float = 300.0" in out and "-O few_shot: str = ''" in out
    assert "gsr: temperature=1.0, top_p=0.9, top_k=5, max_tokens=2048, thinking=False" in out
    assert main(["agents", "nosuch"]) == 2
