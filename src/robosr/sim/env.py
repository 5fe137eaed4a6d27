"""``PerceivedEnvironment``: any environment, observed through render -> perceive -> belief.

It wraps an inner :class:`robosr.bench.env.Environment` that owns the true state (the symbolic
world model, a simulator) and replaces what the agent sees: after every reset, step and observe the
true graph is laid out (:func:`robosr.sim.layout.layout`, incremental), rendered from the camera,
corrupted at the noise level, perceived (names from the tracker, not from the truth) and merged into a
:class:`~robosr.world.belief.Belief`; the belief graph is the observation.

``initial="given"`` (default; GSR-bench hands every agent its initial scene graph) starts from the
true initial graph, as a robot with a map of its scene: the tracker is seeded with
the objects' names and places and keeps to them (closed world), and the belief starts from that
graph; perception then updates it frame by frame.  ``initial="perceived"`` starts from nothing: the
first frame is all the agent knows, objects hidden at the start (inside covered boxes) appear only
when uncovered, and every spurious detection becomes an object (open world).

After each turn the settled scene is seen in a burst of ``frames_per_step`` frames (independent
noise) whose graphs are merged by majority (:func:`~robosr.world.belief.vote`) before the belief
update, as a 10 Hz camera gives several frames while the agent thinks; a location contradicting the
belief must then be seen in ``confirm`` turns in a row.

An executed command is also applied to the belief by the world model before the burst is merged
(prediction, then correction by what is seen): what a robot did is known even where it cannot be
seen, and the moved object's track is the first to re-identify.

Commands name perceived objects.  They are grounded the way a robot grounds them — by place: each
name is the object at that perceived position (optimal assignment of the frame's perceived objects to
the laid-out bodies on 3D centroids, :func:`robosr.perception.metrics.match_names`), and the inner
environment executes the command on those objects.  A name perception never produced is passed
through unchanged (the inner environment refuses it as unknown).  Outcomes (status, reason) are the
inner environment's.
"""

from __future__ import annotations

import re
import zlib
from typing import TYPE_CHECKING

from robosr.bench.env import Outcome, StepOutcome
from robosr.errors import ConfigError, SceneGraphError
from robosr.perception.camera import Camera, overhead_camera
from robosr.perception.metrics import match_names
from robosr.perception.pipeline import Perceiver
from robosr.perception.rules import RULE_SETS
from robosr.schema.graph import SceneGraph
from robosr.sim.layout import Layout, layout
from robosr.sim.noise import apply_noise, noise_level
from robosr.sim.scene import build_scene, render_scene
from robosr.world.belief import Belief, vote

if TYPE_CHECKING:
    from robosr.bench.env import Environment
    from robosr.tasks.task import Task

_NAME = re.compile(r"[\w/-]+")


class PerceivedEnvironment:
    """See the module docstring; ``noise`` is ``clean``/``moderate``/``heavy``; the default camera is
    :func:`~robosr.perception.camera.overhead_camera` (a robot looks down steeply at its workspace)."""

    def __init__(self, inner: Environment, *, noise: str = "clean", camera: Camera | None = None,
                 rules: str = "gsr", seed: int = 0, stride: int = 1, initial: str = "given",
                 frames_per_step: int = 3, confirm: int = 2) -> None:
        noise_level(noise)  # validates the name
        if initial not in ("perceived", "given"):
            raise ConfigError(f"initial must be 'perceived' or 'given', got {initial!r}")
        self.initial = initial
        if frames_per_step < 1:
            raise ConfigError(f"frames_per_step must be >= 1, got {frames_per_step}")
        self.frames_per_step = frames_per_step
        self.confirm = confirm
        self.inner = inner
        self.profile = inner.profile
        self.noise = noise
        self.camera = camera or overhead_camera()
        self.rules = RULE_SETS.get(rules)().build()
        self.seed = seed
        self.stride = stride
        self.frames = 0
        self.ms: list[float] = []
        self._layout: Layout | None = None
        self._belief = Belief()
        self._perceiver = Perceiver(rules=self.rules, stride=stride)
        self._truth: SceneGraph | None = None
        self._to_true: dict[str, str] = {}
        self._graph: SceneGraph | None = None
        self._task_key = ""

    # -- the Environment protocol -------------------------------------------------------------
    def reset(self, task: Task) -> SceneGraph:
        truth = self.inner.reset(task)
        self._layout = None
        self._belief = Belief(confirm=self.confirm)
        self._perceiver = Perceiver(rules=self.rules, stride=self.stride)
        self._to_true = {}
        self._task_key = task.id
        if self.initial == "given":  # a map of the scene at the start: names, places, what is hidden
            self._layout = layout(truth)
            self._perceiver.tracker.seed(self._layout.objects())
            self._perceiver.tracker.closed = True
            self._belief.update(truth)
            self._to_true = {n: n for n in truth.ids}
        return self._see(truth)

    def observe(self) -> SceneGraph:
        """A fresh frame of the inner environment's current state, merged into the belief."""
        return self._see(self.inner.observe())

    def step(self, command: str) -> StepOutcome:
        grounded = self.ground(command)
        out = self.inner.step(grounded)
        if out.status is Outcome.EXECUTED and self._graph is not None:
            self._predict(command)
        graph = self._see(out.graph)  # a new frame every turn (new sensor noise), moved or not
        self._perceiver.tracker.moved = set()
        return StepOutcome(out.status, command if out.command is None else self.unground(out.command), graph,
                           out.reason, self.unground(out.message))

    def close(self) -> None:
        self.inner.close()

    def see(self, truth: SceneGraph, executed: str | None = None) -> SceneGraph:
        """The observation of ``truth`` after ``executed`` (the agent's command text, if one was just
        executed): prediction on the belief, then a new burst of frames — what :meth:`step` does, for a
        driver (the benchmark runner) that executes commands on the inner environment itself."""
        if executed is not None and self._graph is not None:
            self._predict(executed)
        graph = self._see(truth)
        self._perceiver.tracker.moved = set()
        return graph

    # -- internals --------------------------------------------------------------------------------
    def _predict(self, command: str) -> None:
        """What the executed command did, as the world model predicts it on the belief: the belief's
        prior for the next frame, and the moved object's track is the first to re-identify."""
        from robosr.errors import CommandParseError
        from robosr.world.commands import parse_command
        from robosr.world.model import apply_command

        assert self._graph is not None
        try:
            cmd = parse_command(command)
            pred = apply_command(self._graph, cmd, lenient=True, profile=self.profile)
        except (CommandParseError, SceneGraphError):
            return
        if pred.ok:
            self._belief.predict(pred.graph)
            self._perceiver.tracker.moved = {cmd.obj}

    def ground(self, text: str) -> str:
        """The command with perceived names replaced by the objects at those places."""
        return _NAME.sub(lambda m: self._to_true.get(m.group(0), m.group(0)), text)

    def unground(self, text: str) -> str:
        back = {v: k for k, v in self._to_true.items()}
        return _NAME.sub(lambda m: back.get(m.group(0), m.group(0)), text)

    def _see(self, truth: SceneGraph) -> SceneGraph:
        self._layout = layout(truth, self._layout)
        objects = self._layout.objects()
        frame, _ = render_scene(build_scene(objects), self.camera)
        graphs = []
        for _ in range(self.frames_per_step):  # a short burst of frames of the settled scene
            seed = zlib.crc32(f"{self.seed}:{self._task_key}:{self.frames}".encode())
            self.frames += 1
            p = self._perceiver.perceive(apply_noise(frame, self.noise, seed), self.camera)
            self.ms.append(p.ms)
            graphs.append(p.graph)
            names = match_names(list(p.objects), objects)
            for o in p.objects:
                if o.name in names:
                    for k in [k for k, v in self._to_true.items() if v == names[o.name] and k != o.name]:
                        del self._to_true[k]
                    self._to_true[o.name] = names[o.name]
                    for d in o.drawers:
                        self._to_true[f"{o.name}/{d.part}"] = f"{names[o.name]}/{d.part}"
        self._truth = truth
        self._graph = self._belief.update(vote(graphs))
        return self._graph


__all__ = ["PerceivedEnvironment"]
