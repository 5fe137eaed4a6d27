"""How a bad input a hostile new user gives the CLI is run and classified (the table: ``bad_input_cases``).

Each :class:`Case` of ``tests/cli/bad_input_cases.py`` builds its files in a fresh folder and returns
the argv; running it through ``robosr.cli.main.main`` (in-process, or in a memory- and time-capped
subprocess for alias bombs and long runs) is classified as

* ``clear error``: non-zero exit, exactly one ``error: ...`` line on stderr, no traceback, naming what
  the case says it must name (file, field, problem);
* ``correct``: a case that must succeed did, and its post-check holds;
* ``crash``: a traceback, the top-level guard's ``internal error``, a kill or a time-out;
* ``silent wrong``: exit 0 where an error was due, a post-check that fails, or an error that does not
  name what it must;
* ``data lost``: a file that must survive the command was changed or removed.

``tests/cli/test_bad_inputs.py`` asserts every case is ``clear error`` or ``correct``;
``benchmarks/bad_inputs.py`` prints the counts (the closing-note table of issue 10).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "src" / "robosr" / "tasks" / "gsr" / "data" / "saved_configs_sample.yaml"
RECIPES = REPO / "src" / "robosr" / "training" / "configs"
CATEGORIES = ("clear error", "correct", "crash", "silent wrong", "data lost")


@dataclass(frozen=True)
class Result:
    code: int | None
    out: str
    err: str
    crash: str | None = None  # exception type / kill / time-out


@dataclass(frozen=True)
class Case:
    id: str
    group: str
    setup: Callable[[Path], list[str]]
    expect: str = "error"  # "error" | "ok"
    mentions: tuple[str, ...] = ()  # substrings the error (or, for validate, the report) must contain
    check: Callable[[Path, Result], str | None] | None = None  # post-check: None when fine, else the problem
    keep: tuple[str, ...] = ()  # files (relative) that must be byte-identical afterwards
    report: bool = False  # validate's problem listing stands for the error line
    isolated: bool = False  # run in a memory- and time-capped subprocess (alias bombs, long runs)
    budget: float = 60.0  # seconds an isolated case may run
    slow_means: str = "crash"  # what running past the budget is: a hang ("crash") or work on a bad input


# -- running and classifying ----------------------------------------------------------------------
def run_inprocess(argv: list[str]) -> Result:
    from robosr.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except SystemExit as exc:  # pragma: no cover - main returns codes
        return Result(int(exc.code or 0), out.getvalue(), err.getvalue())
    except BaseException as exc:  # whatever escapes is the finding
        tb = traceback.format_exc()
        return Result(None, out.getvalue(), err.getvalue() + tb, crash=type(exc).__name__)
    return Result(code, out.getvalue(), err.getvalue())


_ISOLATED = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))
from robosr.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def run_isolated(argv: list[str], timeout: float = 60.0) -> Result:
    """Run in a fresh interpreter capped at 1.5 GB of address space; on time-out its whole process group
    is killed (a run it started must not outlive the case)."""
    import robosr  # the same robosr this process runs (the benchmark measures older trees too)

    src = str(Path(robosr.__file__).resolve().parents[1])
    env = dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.Popen([sys.executable, "-c", _ISOLATED, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env, start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        return Result(None, "", "", crash=f"time-out after {timeout:.0f} s")
    crash = None
    if p.returncode < 0:
        crash = f"killed by signal {-p.returncode}"
    elif "Traceback (most recent call last)" in err:
        crash = err.strip().splitlines()[-1].split(":")[0]
    return Result(p.returncode, out, err, crash=crash)


def classify(case: Case, tmp: Path) -> tuple[str, str]:
    """``(category, detail)`` for one case run in the fresh folder ``tmp``."""
    argv = case.setup(tmp)
    kept = {k: (tmp / k).read_bytes() for k in case.keep}
    res = run_isolated(argv, case.budget) if case.isolated else run_inprocess(argv)
    if res.crash is not None and res.crash.startswith("time-out") and case.slow_means != "crash":
        return case.slow_means, f"accepted the input and was still working after {case.budget:.0f} s"
    lost = [k for k, b in kept.items() if not (tmp / k).is_file() or (tmp / k).read_bytes() != b]
    err_lines = [ln for ln in res.err.splitlines() if ln.strip()]
    if res.crash is not None or "Traceback (most recent call last)" in res.err or any(
        ln.startswith("error: internal error") for ln in err_lines
    ):
        return "crash", res.crash or (err_lines[-1] if err_lines else "traceback")
    if lost:
        return "data lost", f"changed or removed: {lost}"
    problem = case.check(tmp, res) if case.check is not None else None
    if case.expect == "ok":
        if res.code != 0:
            return "silent wrong", f"exit {res.code}: {err_lines[-1] if err_lines else res.out[-200:]}"
        return ("silent wrong", problem) if problem else ("correct", "")
    if res.code == 0:
        return "silent wrong", f"exit 0 (wanted an error); stdout {res.out[-160:]!r}"
    errors = [ln for ln in err_lines if ln.startswith("error: ")]
    text = res.out + res.err
    if case.report:
        if not errors and not res.out.strip():
            return "silent wrong", f"exit {res.code} without a report"
    elif len(errors) != 1:
        return "silent wrong", f"exit {res.code} with {len(errors)} 'error:' lines: {err_lines[-3:]}"
    missing = [m for m in case.mentions if m.format(tmp=tmp) not in text]
    if missing:
        return "silent wrong", f"the error does not name {missing}: {(errors or err_lines or [''])[-1][:300]}"
    if problem:
        return "silent wrong", problem
    return "clear error", (errors[0] if errors else err_lines[-1] if err_lines else res.out.strip().splitlines()[0])


# -- building bad files ------------------------------------------------------------------------------
def _sample_doc() -> dict:
    return yaml.safe_load(SAMPLE.read_text(encoding="utf-8"))


def _configs_file(tmp: Path, mutate: Callable[[dict], None], name: str = "cfg.yaml") -> Path:
    """The bundled sample's first config (number 1), changed by ``mutate``, as a one-config file."""
    doc = _sample_doc()
    cfg = doc["configs"][0]
    mutate(cfg)
    p = tmp / name
    p.write_text(yaml.safe_dump({"configs": [cfg]}, allow_unicode=True, sort_keys=False), encoding="utf-8")
    return p


def _edges(*extra: str, drop: tuple[str, ...] = ()) -> Callable[[dict], None]:
    def mutate(cfg: dict) -> None:
        edges = [e for e in cfg["scene_graph"]["edges"] if e not in drop]
        cfg["scene_graph"]["edges"] = edges + list(extra)
    return mutate


def _nodes(*extra: str, drop: tuple[str, ...] = ()) -> Callable[[dict], None]:
    def mutate(cfg: dict) -> None:
        nodes = [n for n in cfg["scene_graph"]["nodes"] if n not in drop]
        cfg["scene_graph"]["nodes"] = nodes + list(extra)
    return mutate


CYCLE = _edges("red_cube1(in)blue_box", "blue_box(in)red_cube1", drop=("blue_box(on)table", "red_cube1(on)table"))
UNKNOWN_NODE = _edges("ghost_cube(on)table")
TWO_PLACES = _edges("red_cube1(in)blue_box")
UNKNOWN_RELATION = _edges("red_cube2(under)table", drop=("red_cube2(on)table",))


def _set(key: str, value: object) -> Callable[[dict], None]:
    def mutate(cfg: dict) -> None:
        cfg[key] = value
    return mutate


def _nan_position(cfg: dict) -> None:
    cfg["cubes"][0]["position"]["x"] = float("nan")


def _write(tmp: Path, name: str, data: str | bytes) -> Path:
    p = tmp / name
    p.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, bytes):
        p.write_bytes(data)
    else:
        p.write_text(data, encoding="utf-8")
    return p


def _under_file(tmp: Path, name: str) -> Path:
    blocker = _write(tmp, "plain_file", "not a folder\n")
    return blocker / name


def unwritable_dir(tmp: Path) -> Path:
    """A folder this process cannot create files in (root ignores modes: sysfs refuses even root)."""
    if os.geteuid() == 0:
        return Path("/sys/robosr-unwritable")
    d = tmp / "readonly"
    d.mkdir()
    d.chmod(0o500)
    return d


BINARY = b"\x89PNG\r\n\x1a\n\x00\xff\xfe\xfa binary \xc3\x28 junk"
DEEP_JSON = "[" * 100_000 + "]" * 100_000
BIG_INT = "9" * 5_000
BOMB_LEVELS = ["&a [x, x, x, x, x, x, x, x, x]"] + [
    f"&{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 9) + "]" for i in range(8)
]
BOMB = "[" + ", ".join(BOMB_LEVELS) + "]"  # 9^9 = 387 million strings when expanded


def _sample_text_with(key: str, value: str) -> str:
    """The bundled sample with the first config's ``key:`` line replaced by raw YAML ``value``."""
    lines = SAMPLE.read_text(encoding="utf-8").splitlines()
    for i, ln in enumerate(lines):
        if ln.startswith(f"  {key}:") or ln.startswith(f"- {key}:"):
            lines[i] = ln.split(key)[0] + f"{key}: {value}"
            break
    else:  # pragma: no cover - sample layout changed
        raise AssertionError(f"no {key}: line in the sample")
    return "\n".join(lines) + "\n"


def _graph_doc(**node: object) -> str:
    n = {"id": "red_cube1", "category": "cube", "attributes": {"colour": "red"}}
    n.update(node)
    return json.dumps({"format": "robosr.scene_graph", "version": 1,
                       "nodes": [{"id": "table", "category": "table"}, n],
                       "edges": [[str(n["id"]), "on", "table"]]}, allow_nan=True)


def _recipe(tmp: Path, edit: Callable[[dict], None], base: str = "tiny_sft") -> Path:
    """A bundled recipe changed by ``edit``, its model path pointed at an existing folder (no weights are read)."""
    doc = yaml.safe_load((RECIPES / f"{base}.yaml").read_text(encoding="utf-8"))
    doc["model"]["path"] = str(tmp)
    edit(doc)
    p = tmp / "recipe.yaml"
    p.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return p


def _recipe_set(section: str, key: str, value: object, base: str = "tiny_sft") -> Callable[[Path], list[str]]:
    stage = "grpo" if "grpo" in base else "sft"

    def setup(tmp: Path) -> list[str]:
        def edit(doc: dict) -> None:
            doc.setdefault(section, {})[key] = value
        return ["train", stage, "--config", str(_recipe(tmp, edit, base)), "--dry-run"]
    return setup


def _parquet(tmp: Path) -> Path:
    from robosr.tasks.gsr.configs import load_gsr_tasks
    from robosr.training.data import trajectory_rows, write_rows

    return write_rows(trajectory_rows(load_gsr_tasks(SAMPLE)[:1]), tmp / "data" / "train.parquet")


# -- bench helpers --------------------------------------------------------------------------------------
def _bench(tmp: Path, *extra: str) -> list[str]:
    return ["bench", "gsr", "--agent", "planner", "--out", str(tmp / "run"), "--no-plots", *extra]


def _after_failure(failing: list[str]) -> Callable[[Path], list[str]]:
    """Run a command that must fail option validation, then give the corrected one into the same folder."""
    def setup(tmp: Path) -> list[str]:
        run_inprocess(["bench", "gsr", "--out", str(tmp / "run"), "--no-plots", *failing])
        return _bench(tmp)
    return setup


def _no_run_file(tmp: Path, res: Result) -> str | None:
    return "run.json was written by a run that failed validation" if (tmp / "run" / "run.json").exists() else None


def _completed_run(tmp: Path, corrupt: Callable[[list[bytes]], list[bytes]]) -> list[str]:
    run_inprocess(_bench(tmp))
    p = tmp / "run" / "episodes.jsonl"
    lines = p.read_bytes().splitlines(keepends=True)
    p.write_bytes(b"".join(corrupt(lines)))
    return _bench(tmp)


def _resume_timing(tmp: Path, res: Result) -> str | None:
    t = json.loads((tmp / "run" / "summary.json").read_text(encoding="utf-8"))["timing"]
    if t.get("episodes_this_invocation") != 0 or t.get("episodes_resumed") != 9:
        return f"summary timing after a full resume does not say 0 new / 9 resumed episodes: {t}"
    if t.get("episodes_per_second_this_invocation") is not None:
        return f"a rate over no work: {t}"
    return None


def _lines(n: int) -> Callable[[Path, Result], str | None]:
    def check(tmp: Path, res: Result) -> str | None:
        text = (tmp / "out.jsonl").read_text(encoding="utf-8")
        return None if len(text.splitlines()) == n else f"wrote {len(text.splitlines())} tasks, expected {n}"
    return check


def _pddl_written(tmp: Path, res: Result) -> str | None:
    return None if (tmp / "pddl" / "domain.pddl").is_file() else "no domain.pddl written"


def _summary_with_string_tp(tmp: Path) -> list[str]:
    run_inprocess(_bench(tmp))
    p = tmp / "run" / "summary.json"
    doc = json.loads(p.read_text(encoding="utf-8"))
    doc["overall"]["task_progress"] = "high"
    p.write_text(json.dumps(doc), encoding="utf-8")
    return ["bench", "compare", str(tmp / "run")]


def _timing_after_resume(tmp: Path) -> list[str]:
    run_inprocess(_bench(tmp))
    return _bench(tmp)


def counts(results: list[tuple[Case, str, str]]) -> dict[str, int]:
    out = dict.fromkeys(CATEGORIES, 0)
    for _, cat, _ in results:
        out[cat] += 1
    return out
