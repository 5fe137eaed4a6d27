"""Bring your own agent: ``--agent module:Config``, the ``robosr.agents`` entry points, the ``noop`` floor."""

from __future__ import annotations

import json
import os
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import robosr.agents.base as base
from robosr.agents.base import AGENTS, agent_class, agent_config
from robosr.cli.main import main
from robosr.errors import RegistryError

PLUGIN = '''
from dataclasses import dataclass
from typing import ClassVar

from robosr.agents.base import AgentConfig


@dataclass(frozen=True)
class FirstMoveConfig(AgentConfig):
    name: ClassVar[str] = "first-move"
    target: str = "blue_box"
    patience: int = 1

    def build(self):
        return FirstMoveAgent(self)


class FirstMoveAgent:
    name = "first-move"
    privileged = False

    def __init__(self, config):
        self.config = config

    def reset(self, instruction, graph, task=None):
        self.moved = 0

    def act(self, obs):
        movable = [n.id for n in obs.graph.nodes if n.category not in ("table", "box", "cabinet", "drawer")]
        if self.moved >= self.config.patience or not movable:
            return "Action: END"
        self.moved += 1
        return f"Action: move {movable[0]} into {self.config.target}"


NotAConfig = 3
'''


@pytest.fixture()
def plugin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A plug-in module in the working directory (not on sys.path: the lookup falls back to the cwd)."""
    mod = f"plug_{os.getpid()}_{tmp_path.name}".replace("-", "_")
    (tmp_path / f"{mod}.py").write_text(PLUGIN)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", os.getcwd())])
    return mod  # a fresh module name per test: what it registers in AGENTS never clashes


@pytest.mark.parametrize("workers", [1, 2])
def test_module_path_agent_runs_in_bench_gsr(plugin: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                             workers: int) -> None:
    mod = plugin
    spec = f"{mod}:FirstMoveConfig"
    code = main(["bench", "gsr", "--agent", spec, "-O", "patience=2", "--workers", str(workers), "--no-plots"])
    assert code == 0, capsys.readouterr().err
    out = tmp_path / "runs" / "first-move-reference-seed0"  # the default folder is named from the config's name
    run = json.loads((out / "run.json").read_text())
    assert run["agent"] == spec and run["name"] == "first-move" and run["options"] == {"target": "blue_box",
                                                                                      "patience": 2}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["label"] == "first-move" and summary["overall"]["n"] == 9
    eps = [json.loads(ln) for ln in (out / "episodes.jsonl").read_text().splitlines()]
    assert {e["agent"] for e in eps} == {"first-move"} and all(len(e["steps"]) >= 1 for e in eps)
    assert "| first-move | reference |" in capsys.readouterr().out


def test_module_path_errors(plugin: str) -> None:
    mod = plugin
    with pytest.raises(RegistryError, match="cannot import 'no_such_module_x'"):
        agent_class("no_such_module_x:Config")
    with pytest.raises(RegistryError, match="has no attribute 'Missing'"):
        agent_class(f"{mod}:Missing")
    with pytest.raises(RegistryError, match="expected a dataclass subclass"):
        agent_class(f"{mod}:NotAConfig")
    with pytest.raises(RegistryError, match="module path"):
        agent_class(":Config")
    with pytest.raises(RegistryError, match=r"unknown agent 'nobody'.*noop"):
        agent_class("nobody")


def test_entry_point_agents(plugin: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    mod = plugin
    sys.path.insert(0, str(tmp_path))
    name = f"ep-{mod}"
    ep = EntryPoint(name=name, value=f"{mod}:FirstMoveConfig", group="robosr.agents")
    broken = EntryPoint(name=f"broken-{mod}", value="no_such_module_y:Config", group="robosr.agents")
    monkeypatch.setattr(base, "_entry_points", lambda: [ep, broken])
    cfg = agent_config(name, {"patience": 3})
    assert type(cfg).__name__ == "FirstMoveConfig" and cfg.build().name == "first-move"
    assert name in AGENTS
    with pytest.raises(RegistryError, match="failed to load"):
        agent_class(f"broken-{mod}")
    with pytest.raises(RegistryError, match=rf"known: .*{name}"):
        agent_class("nobody")


def test_noop_floor(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "noop"
    assert main(["bench", "gsr", "--agent", "noop", "--out", str(out), "--no-plots"]) == 0
    eps = [json.loads(ln) for ln in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(eps) == 9 and all(len(e["steps"]) == 1 and e["end_reason"] == "agent_end" for e in eps)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["overall"]["success_rate"] == 0.0 and summary["overall"]["task_progress"] < 0.5
    assert "| noop | reference |" in capsys.readouterr().out
