"""The classical-planning baseline: a robosr task through unified-planning + Fast Downward.

The task is exported as PDDL text (:mod:`robosr.planning.pddl`), read back by
unified-planning's ``PDDLReader`` (so the text itself is what gets planned),
given a plan-length metric and solved by ``fast-downward-opt`` (A* with
LM-cut, optimal), so plan lengths compare directly with robosr's A*.
unified-planning is an optional extra (``pip install robosr[planning]``) and
is imported only here, inside the functions.
"""

from __future__ import annotations

import os
import tempfile
import time
import warnings
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from robosr.errors import BackendError
from robosr.planning.pddl import PddlTask, export_pddl, parse_pddl_plan
from robosr.schema.graph import SceneGraph
from robosr.world.commands import Command
from robosr.world.goals import Goal, GroundGoal
from robosr.world.model import World

DEFAULT_ENGINE = "fast-downward-opt"
_INSTALL_HINT = "install the planning extra: pip install 'robosr[planning]' (unified-planning, up-fast-downward)"


class ClassicalStatus(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    MEMOUT = "memout"
    UNSUPPORTED = "unsupported"  # the engine rejected the problem's features
    ERROR = "error"


@dataclass(frozen=True, slots=True)
class ClassicalResult:
    """Outcome of one classical-planner run.

    ``seconds`` covers reading the PDDL text and solving; ``planner_seconds`` only the engine call
    (for Fast Downward: writing PDDL, its translator and search subprocess, reading the plan).
    """

    status: ClassicalStatus
    commands: tuple[Command, ...]
    seconds: float
    planner_seconds: float
    engine: str
    optimal: bool  # the engine guarantees the plan is shortest
    pddl: PddlTask

    @property
    def solved(self) -> bool:
        return self.status is ClassicalStatus.SOLVED

    @property
    def length(self) -> int:
        return len(self.commands)

    @property
    def texts(self) -> tuple[str, ...]:
        return tuple(str(c) for c in self.commands)


def _import_up() -> Any:
    try:
        import unified_planning.shortcuts as shortcuts
    except ImportError as exc:
        raise BackendError(f"unified-planning is not installed ({exc}); {_INSTALL_HINT}") from None
    return shortcuts


def engine_available(name: str = DEFAULT_ENGINE) -> bool:
    """Whether unified-planning and the named engine can be used here."""
    try:
        shortcuts = _import_up()
    except BackendError:
        return False
    return name in shortcuts.get_environment().factory.engines


def _status(up_status: Any) -> tuple[ClassicalStatus, bool]:
    from unified_planning.engines import PlanGenerationResultStatus as S

    table = {
        S.SOLVED_OPTIMALLY: (ClassicalStatus.SOLVED, True),
        S.SOLVED_SATISFICING: (ClassicalStatus.SOLVED, False),
        S.UNSOLVABLE_PROVEN: (ClassicalStatus.UNSOLVABLE, False),
        S.UNSOLVABLE_INCOMPLETELY: (ClassicalStatus.UNSOLVABLE, False),
        S.TIMEOUT: (ClassicalStatus.TIMEOUT, False),
        S.MEMOUT: (ClassicalStatus.MEMOUT, False),
        S.UNSUPPORTED_PROBLEM: (ClassicalStatus.UNSUPPORTED, False),
    }
    return table.get(up_status, (ClassicalStatus.ERROR, False))


def read_pddl(task: PddlTask) -> Any:
    """The unified-planning ``Problem`` read from ``task``'s PDDL text (with a plan-length metric)."""
    shortcuts = _import_up()
    from unified_planning.io import PDDLReader
    from unified_planning.model.metrics import MinimizeSequentialPlanLength

    shortcuts.get_environment().credits_stream = None
    try:
        with warnings.catch_warnings():  # unified-planning's reader uses deprecated pyparsing names
            warnings.simplefilter("ignore", DeprecationWarning)
            problem = PDDLReader().parse_problem_string(task.domain, task.problem)
    except Exception as exc:  # the reader raises several unrelated exception types
        raise BackendError(f"unified-planning cannot read the exported PDDL: {exc}") from exc
    problem.add_quality_metric(MinimizeSequentialPlanLength())
    return problem


def _private_translator_output(planner: Any, workdir: str) -> None:
    """Give this run its own translator file.

    Fast Downward's driver writes ``output.sas`` into the *current directory*, so two runs
    sharing one (parallel processes, test workers) can read each other's task and return a
    wrong plan.  unified-planning exposes no option for it, so the engine's command line gets
    the driver's ``--sas-file`` pointing into a private directory.
    """
    get_cmd = getattr(planner, "_get_cmd", None)
    if get_cmd is None:  # not a Fast Downward PDDL engine
        return

    def cmd(domain_filename: str, problem_filename: str, plan_filename: str) -> list[str]:
        parts = list(get_cmd(domain_filename, problem_filename, plan_filename))
        if "--plan-file" in parts and "--sas-file" not in parts:
            at = parts.index("--plan-file") + 2
            parts[at:at] = ["--sas-file", os.path.join(workdir, "output.sas")]
        return parts

    planner._get_cmd = cmd


def solve_pddl(task: PddlTask, *, engine: str = DEFAULT_ENGINE, timeout: float | None = None) -> ClassicalResult:
    """Plan ``task`` with a unified-planning engine and map the plan back to robosr commands."""
    shortcuts = _import_up()
    t0 = time.perf_counter()
    problem = read_pddl(task)
    if engine not in shortcuts.get_environment().factory.engines:
        raise BackendError(f"unified-planning engine {engine!r} is not installed; {_INSTALL_HINT}")
    t1 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="robosr-fd-") as workdir, \
                shortcuts.OneshotPlanner(name=engine) as planner:
            _private_translator_output(planner, workdir)
            res = planner.solve(problem, timeout=timeout)
    except Exception as exc:
        raise BackendError(f"engine {engine!r} failed on problem {problem.name!r}: {exc}") from exc
    t2 = time.perf_counter()
    status, optimal = _status(res.status)
    commands: tuple[Command, ...] = ()
    if status is ClassicalStatus.SOLVED:
        steps = [(a.action.name, [p.object().name for p in a.actual_parameters]) for a in res.plan.actions]
        commands = parse_pddl_plan(task, steps)
    return ClassicalResult(status, commands, time.perf_counter() - t0, t2 - t1, engine, optimal, task)


def solve_classical(world: World | SceneGraph, goal: GroundGoal | Goal, *, engine: str = DEFAULT_ENGINE,
                    timeout: float | None = None, name: str = "task") -> ClassicalResult:
    """Export ``world``/``goal`` to PDDL and plan it with ``engine`` (default: optimal Fast Downward)."""
    _import_up()
    return solve_pddl(export_pddl(world, goal, name=name), engine=engine, timeout=timeout)
