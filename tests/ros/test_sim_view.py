"""The perceiving simulator's view (robosr.ros.sim_view) and its two protocol messages, without sockets."""

from __future__ import annotations

import json
from typing import Any

import pytest

from robosr.bench.env import Outcome
from robosr.bench.symbolic import SymbolicEnvironment
from robosr.cli.main import main
from robosr.errors import ConfigError, ProtocolError
from robosr.ros import protocol as P
from robosr.ros.sim_view import SimView
from robosr.schema.wire import to_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

TASK = load_gsr_tasks(sample_configs_path())[0]  # gsr-1: red cubes into blue_box


def test_ground_truth_payload_round_trips_and_is_strict() -> None:
    truth = P.TruthGraph(P.WireGraph(12, ("table", "a"), ("a(on)table",)), 3, (("a2", "a"),), ("close", "close b"))
    assert P.parse_truth_payload(P.truth_payload(truth)) == truth
    doc = json.loads(P.truth_payload(truth))
    for bad, why in [({**doc, "extra": 1}, "unknown keys"), ({**doc, "version": 2}, "version"),
                     ({**doc, "turn": -1}, "'turn'"), ({**doc, "grounding": {"a": 1}}, "'grounding'"),
                     ({**doc, "perturbation": {"kind": "close"}}, "'perturbation'"),
                     ({**doc, "nodes": "a"}, "'nodes'")]:
        with pytest.raises(ProtocolError, match=why):
            P.parse_truth_payload(json.dumps(bad))
    assert P.parse_frame_request(P.frame_request_payload(4)) == 4
    for bad in ('{"turn": "4"}', '{"turn": 4, "x": 1}', "[4]", "{"):
        with pytest.raises(ProtocolError, match="frame_request"):
            P.parse_frame_request(bad)


class _Swap:
    """A stand-in perception model: it sees the truth, but its tracker swapped two cubes' names."""

    def start(self, task: Any, profile: str, seed: int) -> _Swap:
        self.first = task.graph
        self.frames = 0
        self.told: list[str] = []
        return self

    def frame(self, truth: Any, fresh: bool) -> Any:
        self.frames += 1
        return truth

    def ground(self, text: str) -> str:
        return text.replace("red_cube1", "@").replace("red_cube2", "red_cube1").replace("@", "red_cube2")

    def executed(self, text: str) -> None:
        self.told.append(text)

    def grounding(self) -> dict[str, str]:
        return {"red_cube1": "red_cube2", "red_cube2": "red_cube1"}


def _view(**kwargs: Any) -> tuple[SimView, SymbolicEnvironment]:
    env = SymbolicEnvironment("gsr")
    env.reset(TASK)
    view = SimView(env, **kwargs)
    view.start(TASK)
    return view, env


def test_commands_are_grounded_and_an_executed_one_starts_the_next_turn() -> None:
    swap = _Swap()
    view, env = _view(perception=swap)
    out = view.step("move red_cube1 in blue_box")
    assert out.status is Outcome.EXECUTED
    assert "red_cube2(in)blue_box" in to_wire(env.observe())[1]  # executed on the object at that place
    assert (view.turn, swap.frames, swap.told) == (1, 1, ["move red_cube1 in blue_box"])  # the agent's text
    assert view.step("move red_cube1 in yellow_cube1").status is not Outcome.EXECUTED and view.turn == 1
    assert not view.request(1) and view.turn == 1  # a duplicated or stale request changes nothing
    assert view.request(2) and (view.turn, swap.frames) == (2, 2)
    with pytest.raises(ConfigError, match="turn 5 requested"):
        view.request(5)
    (t_topic, t_data), (g_topic, g_data) = view.payloads(99)
    assert (t_topic, g_topic) == (P.GROUND_TRUTH, P.SCENE_GRAPH)
    truth = P.parse_truth_payload(t_data)
    assert (truth.turn, dict(truth.grounding), truth.graph.timestamp) == (2, swap.grounding(), 99)
    assert P.parse_graph_payload(g_data).timestamp == 99


def test_displacements_are_seeded_per_task_and_turn() -> None:
    runs = []
    for _ in range(2):
        view, env = _view(perturb_p=1.0, seed=3)
        view.step("move red_cube1 in blue_box")
        runs.append((P.parse_truth_payload(view.payloads(1)[0][1]).perturbation, env.state))
    assert runs[0] == runs[1] and runs[0][0] is not None and view.perturbations == 1
    plain, _ = _view()
    assert [t for t, _ in plain.payloads(1)] == [P.SCENE_GRAPH]  # nothing extra without perception/displacements
    with pytest.raises(ConfigError, match=r"\[0, 1\]"):
        _view(perturb_p=1.5)


def test_bad_perceive_options_are_config_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ros", "sim", "--noise", "heavy"]) == 2
    assert "--noise needs --perceive" in capsys.readouterr().err
    assert main(["ros", "sim", "--perceive", "--noise", "loud"]) == 2
    assert "unknown noise level" in capsys.readouterr().err
    assert main(["ros", "sim", "--perturb-p", "2"]) == 2
    assert "[0, 1]" in capsys.readouterr().err
    assert main(["bench", "gsr", "-a", "planner", "--env", "ros", "--observe", "corrupted"]) == 2
    assert "--observe perception" in capsys.readouterr().err
