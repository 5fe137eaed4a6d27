"""The table of bad inputs a hostile new user gives the CLI, and the classifier of what happened.

Each :class:`Case` builds its files in a fresh folder and returns the argv; running it through
``robosr.cli.main.main`` (in-process, or in a memory-capped subprocess for alias bombs) is classified as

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


# -- the table ------------------------------------------------------------------------------------------
def _gi(tmp: Path, configs: Path | str) -> list[str]:
    return ["gsr", "import", str(configs), "--out", str(tmp / "out.jsonl")]


CASES: list[Case] = [
    # gsr import: paths
    Case("gsr-import: configs is a directory", "gsr import", lambda t: _gi(t, t), mentions=("{tmp}", "directory")),
    Case("gsr-import: configs under a file", "gsr import", lambda t: _gi(t, _under_file(t, "c.yaml")),
         mentions=("c.yaml",)),
    Case("gsr-import: configs missing", "gsr import", lambda t: _gi(t, t / "nope.yaml"), mentions=("nope.yaml",)),
    Case("gsr-import: --out is a directory", "gsr import",
         lambda t: ["gsr", "import", str(SAMPLE), "--out", str(t)], mentions=("{tmp}", "directory")),
    Case("gsr-import: --out under a file", "gsr import",
         lambda t: ["gsr", "import", str(SAMPLE), "--out", str(_under_file(t, "o.jsonl"))], mentions=("o.jsonl",)),
    Case("gsr-import: --out not writable", "gsr import",
         lambda t: ["gsr", "import", str(SAMPLE), "--out", str(unwritable_dir(t) / "o.jsonl")],
         mentions=("o.jsonl",)),
    # gsr import: hostile content
    Case("gsr-import: binary file", "gsr import", lambda t: _gi(t, _write(t, "b.yaml", BINARY)), mentions=("b.yaml",)),
    Case("gsr-import: NUL bytes in UTF-8 YAML", "gsr import",
         lambda t: _gi(t, _write(t, "n.yaml", SAMPLE.read_text(encoding="utf-8").replace("name:", "na\0me:", 1))),
         mentions=("n.yaml",)),
    Case("gsr-import: deeply nested YAML", "gsr import",
         lambda t: _gi(t, _write(t, "d.yaml", "configs: " + DEEP_JSON + "\n")), mentions=("d.yaml",)),
    Case("gsr-import: deeply nested block YAML", "gsr import",
         lambda t: _gi(t, _write(t, "d.yaml", "configs:\n" + "".join(" " * i + "- \n" for i in range(1, 3000)))),
         mentions=("d.yaml",)),
    Case("gsr-import: integer over 4,300 digits", "gsr import",
         lambda t: _gi(t, _write(t, "i.yaml", _sample_text_with("number", BIG_INT))), mentions=("i.yaml", "number")),
    Case("gsr-import: alias bomb in id:", "gsr import",
         lambda t: _gi(t, _write(t, "bomb.yaml", _sample_text_with("id", BOMB))), mentions=("bomb.yaml",),
         isolated=True),
    Case("gsr-import: alias bomb in name:", "gsr import",
         lambda t: _gi(t, _write(t, "bomb.yaml", _sample_text_with("name", BOMB))), mentions=("bomb.yaml",),
         isolated=True),
    Case("gsr-import: id is a mapping", "gsr import", lambda t: _gi(t, _configs_file(t, _set("id", {"a": [1]}))),
         mentions=("cfg.yaml", "id")),
    Case("gsr-import: name is a list", "gsr import", lambda t: _gi(t, _configs_file(t, _set("name", ["x"]))),
         mentions=("cfg.yaml", "name")),
    Case("gsr-import: NaN position", "gsr import", lambda t: _gi(t, _configs_file(t, _nan_position)),
         mentions=("cfg.yaml", "position")),
    # gsr import: scene graphs that robosr validate rejects
    Case("gsr-import: containment cycle", "gsr import", lambda t: _gi(t, _configs_file(t, CYCLE)),
         mentions=("cfg.yaml", "number 1", "cycle")),
    Case("gsr-import: edge to unknown node", "gsr import", lambda t: _gi(t, _configs_file(t, UNKNOWN_NODE)),
         mentions=("number 1", "ghost_cube")),
    Case("gsr-import: object in two places", "gsr import", lambda t: _gi(t, _configs_file(t, TWO_PLACES)),
         mentions=("number 1", "red_cube1")),
    Case("gsr-import: unknown relation", "gsr import", lambda t: _gi(t, _configs_file(t, UNKNOWN_RELATION)),
         mentions=("number 1", "under")),
    Case("gsr-import: trailing newline in a node name", "gsr import",
         lambda t: _gi(t, _configs_file(t, _nodes("red_cube6\n", drop=("red_cube6",)))), mentions=("number 1",)),
    Case("gsr-import: trailing newline in an edge", "gsr import",
         lambda t: _gi(t, _configs_file(t, _edges("red_cube6(on)table\n", drop=("red_cube6(on)table",)))),
         mentions=("number 1",)),
    Case("gsr-import: NUL in a node id", "gsr import",
         lambda t: _gi(t, _configs_file(t, _nodes("red\0cube7"))), mentions=("number 1", "U+0000")),
    Case("gsr-import: bidi override in a node id", "gsr import",
         lambda t: _gi(t, _configs_file(t, _nodes("red_cube7\u202e"))), mentions=("number 1", "U+202E")),
    Case("gsr-import: no configs at all", "gsr import", lambda t: _gi(t, _write(t, "e.yaml", "configs: []\n")),
         mentions=("e.yaml", "no configs")),
    Case("gsr-import: a bad config keeps the previous --out", "gsr import",
         lambda t: (_write(t, "out.jsonl", "previous\n"), _gi(t, _configs_file(t, CYCLE)))[1],
         mentions=("number 1",), keep=("out.jsonl",)),
    Case("gsr-import: a key given twice", "gsr import",
         lambda t: _gi(t, _write(t, "dup.yaml", _sample_text_with("number", "1\n  number: 2"))),
         mentions=("dup.yaml", "number", "twice")),
    Case("gsr-import: the sample", "gsr import", lambda t: _gi(t, SAMPLE), expect="ok", check=_lines(9)),
    # gsr generate
    Case("gsr-generate: --per-cell 0", "gsr generate",
         lambda t: ["gsr", "generate", "--out", str(t / "g.yaml"), "--per-cell", "0"], mentions=("--per-cell",)),
    Case("gsr-generate: --per-cell -3", "gsr generate",
         lambda t: ["gsr", "generate", "--out", str(t / "g.yaml"), "--per-cell", "-3"], mentions=("--per-cell",)),
    Case("gsr-generate: --out is a directory", "gsr generate",
         lambda t: ["gsr", "generate", "--out", str(t), "--per-cell", "1"], mentions=("{tmp}", "directory")),
    Case("gsr-generate: --out under a file", "gsr generate",
         lambda t: ["gsr", "generate", "--out", str(_under_file(t, "g.yaml")), "--per-cell", "1"],
         mentions=("g.yaml",)),
    Case("gsr-generate: --per-cell 0 keeps the previous --out", "gsr generate",
         lambda t: (_write(t, "g.yaml", "previous\n"), ["gsr", "generate", "--out", str(t / "g.yaml"), "-n", "0"])[1],
         mentions=("--per-cell",), keep=("g.yaml",)),
    # plan
    Case("plan: containment cycle", "plan", lambda t: ["plan", str(_configs_file(t, CYCLE))],
         mentions=("number 1", "cycle")),
    Case("plan: edge to unknown node", "plan", lambda t: ["plan", str(_configs_file(t, UNKNOWN_NODE))],
         mentions=("number 1", "ghost_cube")),
    Case("plan: object in two places", "plan", lambda t: ["plan", str(_configs_file(t, TWO_PLACES))],
         mentions=("number 1", "red_cube1")),
    Case("plan: configs is a directory", "plan", lambda t: ["plan", str(t)], mentions=("{tmp}",)),
    Case("plan: binary configs", "plan", lambda t: ["plan", str(_write(t, "b.yaml", BINARY))], mentions=("b.yaml",)),
    Case("plan: --max-expansions 0", "plan", lambda t: ["plan", "--max-expansions", "0"],
         mentions=("--max-expansions",)),
    Case("plan: --engine bogus", "plan", lambda t: ["plan", "--engine", "bogus"], mentions=("--engine",)),
    Case("plan: --number 5 (no such config)", "plan", lambda t: ["plan", "--number", "5"], mentions=("--number 5",)),
    # pddl
    Case("pddl: --number 5 (no such config)", "pddl", lambda t: ["pddl", "--number", "5", "--out", str(t / "p")],
         mentions=("--number 5",)),
    Case("pddl: --out is a file", "pddl",
         lambda t: ["pddl", "--number", "1", "--out", str(_write(t, "p", "x"))], mentions=("{tmp}",)),
    Case("pddl: --out under a file", "pddl",
         lambda t: ["pddl", "--number", "1", "--out", str(_under_file(t, "p"))], mentions=("plain_file",)),
    Case("pddl: invalid scene", "pddl", lambda t: ["pddl", str(_configs_file(t, CYCLE)), "--out", str(t / "p")],
         mentions=("number 1", "cycle")),
    Case("pddl: an invalid scene keeps the previous export", "pddl",
         lambda t: (_write(t, "p/domain.pddl", "(define)\n"),
                    ["pddl", str(_configs_file(t, UNKNOWN_NODE)), "--out", str(t / "p")])[1],
         mentions=("ghost_cube",), keep=("p/domain.pddl",)),
    Case("pddl: one config", "pddl", lambda t: ["pddl", "--number", "1", "--out", str(t / "pddl")], expect="ok",
         check=_pddl_written),
    # validate
    Case("validate: a directory", "validate", lambda t: ["validate", str(t)], mentions=("{tmp}", "directory")),
    Case("validate: missing file", "validate", lambda t: ["validate", str(t / "g.json")], mentions=("g.json",)),
    Case("validate: binary file", "validate", lambda t: ["validate", str(_write(t, "g.json", BINARY))],
         mentions=("g.json",)),
    Case("validate: deeply nested JSON", "validate", lambda t: ["validate", str(_write(t, "g.json", DEEP_JSON))],
         mentions=("g.json",)),
    Case("validate: integer over 4,300 digits", "validate",
         lambda t: ["validate", str(_write(t, "g.json", '{"nodes": [], "edges": [], "timestamp": ' + BIG_INT + "}"))],
         mentions=("g.json",)),
    Case("validate: NaN position", "validate",
         lambda t: ["validate", str(_write(t, "g.json", _graph_doc(geometry={"pose": {"position": [float("nan"), 0, 0]}})))],
         mentions=("red_cube1", "finite"), report=True),
    Case("validate: infinite position", "validate",
         lambda t: ["validate", str(_write(t, "g.json", _graph_doc(geometry={"pose": {"position": [0, float("inf"), 0]}})))],
         mentions=("red_cube1", "finite"), report=True),
    Case("validate: infinite yaw", "validate",
         lambda t: ["validate", str(_write(t, "g.json", _graph_doc(
             geometry={"pose": {"position": [0, 0, 0], "yaw": float("-inf")}})))],
         mentions=("red_cube1", "finite"), report=True),
    Case("validate: NUL in an id", "validate", lambda t: ["validate", str(_write(t, "g.json", _graph_doc(id="red\0cube")))],
         mentions=("U+0000",), report=True),
    Case("validate: newline in an id", "validate",
         lambda t: ["validate", str(_write(t, "g.json", _graph_doc(id="red\ncube")))], mentions=("U+000A",), report=True),
    Case("validate: bidi override in an id", "validate",
         lambda t: ["validate", str(_write(t, "g.json", _graph_doc(id="red\u202ecube")))], mentions=("U+202E",),
         report=True),
    Case("validate: wire name with trailing newline", "validate",
         lambda t: ["validate", str(_write(t, "w.json", json.dumps({"nodes": ["table", "red_cube1\n"],
                                                                    "edges": ["red_cube1(on)table"]})))],
         mentions=("w.json", "red_cube1"), report=True),
    Case("validate: wire edge with trailing newline", "validate",
         lambda t: ["validate", str(_write(t, "w.json", json.dumps({"nodes": ["table", "red_cube1"],
                                                                    "edges": ["red_cube1(on)table\n"]})))],
         mentions=("w.json", "red_cube1"), report=True),
    Case("validate: a valid graph", "validate", lambda t: ["validate", str(_write(t, "g.json", _graph_doc()))],
         expect="ok"),
    # schema
    Case("schema: prints the JSON Schema", "schema", lambda t: ["schema"], expect="ok",
         check=lambda t, r: None if json.loads(r.out).get("title") else "no schema title"),
    # bench gsr: option validation must fail before run.json
    Case("bench: --max-steps 0", "bench gsr", lambda t: _bench(t, "--max-steps", "0"), mentions=("max_steps",),
         check=_no_run_file),
    Case("bench: corrected after --max-steps 0", "bench gsr",
         _after_failure(["--agent", "planner", "--max-steps", "0"]), expect="ok"),
    Case("bench: --perturb-p 1.5", "bench gsr", lambda t: _bench(t, "--mode", "perturb", "--perturb-p", "1.5"),
         mentions=("1.5",), check=_no_run_file),
    Case("bench: corrected after --perturb-p 1.5", "bench gsr",
         _after_failure(["--agent", "planner", "--perturb-p", "1.5"]), expect="ok"),
    Case("bench: --agent llm without model", "bench gsr",
         lambda t: ["bench", "gsr", "--agent", "llm", "--out", str(t / "run"), "--no-plots"], mentions=("model",),
         check=_no_run_file),
    Case("bench: corrected after --agent llm without model", "bench gsr", _after_failure(["--agent", "llm"]),
         expect="ok"),
    Case("bench: --workers 0", "bench gsr", lambda t: _bench(t, "--workers", "0"), mentions=("workers",),
         check=_no_run_file),
    Case("bench: --mode bogus", "bench gsr", lambda t: _bench(t, "--mode", "bogus"), mentions=("bogus",),
         check=_no_run_file),
    Case("bench: --agent bogus", "bench gsr",
         lambda t: ["bench", "gsr", "--agent", "bogus", "--out", str(t / "run")], mentions=("bogus",)),
    Case("bench: --agent-option not key=value", "bench gsr", lambda t: _bench(t, "-O", "oops"), mentions=("oops",)),
    Case("bench: --generate 0", "bench gsr", lambda t: _bench(t, "--generate", "0"), mentions=("--generate",)),
    Case("bench: --out is a file", "bench gsr",
         lambda t: ["bench", "gsr", "--agent", "planner", "--out", str(_write(t, "run", "x")), "--no-plots"],
         mentions=("run",)),
    Case("bench: --out under a file", "bench gsr",
         lambda t: ["bench", "gsr", "--agent", "planner", "--out", str(_under_file(t, "run")), "--no-plots"],
         mentions=("plain_file",)),
    Case("bench: --out not writable", "bench gsr",
         lambda t: ["bench", "gsr", "--agent", "planner", "--out", str(unwritable_dir(t) / "run"), "--no-plots"],
         mentions=("run",)),
    Case("bench: --instructions binary", "bench gsr",
         lambda t: _bench(t, "--instructions", str(_write(t, "i.json", BINARY))), mentions=("i.json",)),
    Case("bench: --instructions is a directory", "bench gsr", lambda t: _bench(t, "--instructions", str(t)),
         mentions=("{tmp}",)),
    Case("bench: --instructions deeply nested", "bench gsr",
         lambda t: _bench(t, "--instructions", str(_write(t, "i.json", DEEP_JSON))), mentions=("i.json",)),
    Case("bench: --instructions integer over 4,300 digits", "bench gsr",
         lambda t: _bench(t, "--instructions", str(_write(t, "i.json", '{"1": ' + BIG_INT + "}"))),
         mentions=("i.json",)),
    Case("bench: --instructions with a NUL character", "bench gsr",
         lambda t: _bench(t, "--instructions", str(_write(t, "i.json", json.dumps({"1": "move\0 all"})))),
         mentions=("i.json", "U+0000")),
    Case("bench: --instructions with a key given twice", "bench gsr",
         lambda t: _bench(t, "--instructions", str(_write(t, "i.json", '{"1": "move all", "1": "put all"}'))),
         mentions=("i.json", "twice")),
    Case("bench: --workers 2 --agent llm without model", "bench gsr",
         lambda t: ["bench", "gsr", "--agent", "llm", "--workers", "2", "--out", str(t / "run"), "--no-plots"],
         mentions=("model",), check=_no_run_file),
    Case("bench: --agent model on a folder without weights", "bench gsr",
         lambda t: ["bench", "gsr", "--agent", "model", "-O", f"model_path={t}", "--out", str(t / "run"), "--no-plots"],
         mentions=("{tmp}",), check=_no_run_file),
    Case("bench: --configs containment cycle", "bench gsr",
         lambda t: _bench(t, "--configs", str(_configs_file(t, CYCLE))), mentions=("number 1", "cycle")),
    Case("bench: --configs unknown relation", "bench gsr",
         lambda t: _bench(t, "--configs", str(_configs_file(t, UNKNOWN_RELATION))), mentions=("number 1", "under")),
    Case("bench: --configs alias bomb", "bench gsr",
         lambda t: _bench(t, "--configs", str(_write(t, "bomb.yaml", _sample_text_with("name", BOMB)))),
         mentions=("bomb.yaml",), isolated=True),
    Case("bench: episodes.jsonl binary line (not last)", "bench gsr",
         lambda t: _completed_run(t, lambda ls: [ls[0], BINARY + b"\n", *ls[1:]]),
         mentions=("episodes.jsonl:2",), keep=("run/episodes.jsonl",)),
    Case("bench: episodes.jsonl deeply nested line", "bench gsr",
         lambda t: _completed_run(t, lambda ls: [DEEP_JSON.encode() + b"\n", *ls]),
         mentions=("episodes.jsonl:1",), keep=("run/episodes.jsonl",)),
    Case("bench: episodes.jsonl integer over 4,300 digits", "bench gsr",
         lambda t: _completed_run(t, lambda ls: [b'{"seed": ' + BIG_INT.encode() + b"}\n", *ls]),
         mentions=("episodes.jsonl:1",), keep=("run/episodes.jsonl",)),
    Case("bench: episodes.jsonl with a NaN score", "bench gsr",
         lambda t: _completed_run(t, lambda ls: [ls[0].replace(b'"official_progress": 1.0', b'"official_progress": NaN'),
                                                 *ls[1:]]),
         mentions=("episodes.jsonl:1", "NaN"), keep=("run/episodes.jsonl",)),
    Case("bench: episodes.jsonl torn last line (cut UTF-8)", "bench gsr",
         lambda t: _completed_run(t, lambda ls: [*ls[:-1], ls[-1][:40] + "\u00e9".encode()[:1]]), expect="ok",
         check=lambda t, r: None if len((t / "run" / "episodes.jsonl").read_text("utf-8").splitlines()) == 9
         else "episodes.jsonl does not hold the 9 episodes after the resume"),
    Case("bench: summary after a full resume", "bench gsr", _timing_after_resume, expect="ok",
         check=_resume_timing),
    Case("bench: --perturb-p nan", "bench gsr", lambda t: _bench(t, "--mode", "perturb", "--perturb-p", "nan"),
         mentions=("nan",), check=_no_run_file),
    Case("bench: --instructions key is a superscript digit", "bench gsr",
         lambda t: _bench(t, "--instructions", str(_write(t, "i.json", json.dumps({"\u00b2": "move all"})))),
         mentions=("i.json",)),
    Case("bench: --instructions key of 5,000 digits", "bench gsr",
         lambda t: _bench(t, "--instructions", str(_write(t, "i.json", json.dumps({BIG_INT: "move all"})))),
         mentions=("i.json",)),
    Case("bench: run.json is binary", "bench gsr",
         lambda t: (_write(t, "run/run.json", BINARY), _bench(t))[1], mentions=("run.json",),
         keep=("run/run.json",)),
    Case("bench: run.json is a JSON list", "bench gsr",
         lambda t: (_write(t, "run/run.json", "[1, 2]"), _bench(t))[1], mentions=("run.json",),
         keep=("run/run.json",)),
    Case("bench: episodes.jsonl is a directory", "bench gsr",
         lambda t: ((t / "run" / "episodes.jsonl").mkdir(parents=True), _bench(t))[1], mentions=("episodes.jsonl",)),
    Case("bench: another configuration into a finished run", "bench gsr",
         lambda t: (run_inprocess(_bench(t)), _bench(t, "--seed", "3"))[1], mentions=("seed",),
         keep=("run/episodes.jsonl", "run/run.json", "run/summary.json")),
    Case("bench: planner on the sample", "bench gsr", lambda t: _bench(t), expect="ok"),
    # bench compare
    Case("bench-compare: missing run", "bench compare", lambda t: ["bench", "compare", str(t / "none")],
         mentions=("none",)),
    Case("bench-compare: binary summary", "bench compare",
         lambda t: ["bench", "compare", str(_write(t, "r/summary.json", BINARY).parent)], mentions=("summary.json",)),
    Case("bench-compare: deeply nested summary", "bench compare",
         lambda t: ["bench", "compare", str(_write(t, "r/summary.json", DEEP_JSON).parent)],
         mentions=("summary.json",)),
    Case("bench-compare: summary without cells", "bench compare",
         lambda t: ["bench", "compare", str(_write(t, "r/summary.json", json.dumps(
             {"format": "robosr.bench.summary", "version": 1, "agent": "x", "privileged": False, "mode": "reference"}))
             .parent)],
         mentions=("summary.json", "cells")),
    Case("bench-compare: summary with a string TP", "bench compare", _summary_with_string_tp,
         mentions=("summary.json", "task_progress")),
    Case("bench-compare: --out is a directory", "bench compare",
         lambda t: (run_inprocess(_bench(t)), ["bench", "compare", str(t / "run"), "--out", str(t)])[1],
         mentions=("{tmp}", "directory")),
    Case("bench-compare: a missing run keeps the previous --out", "bench compare",
         lambda t: (_write(t, "table.md", "previous\n"), ["bench", "compare", str(t / "none"), "--out",
                                                          str(t / "table.md")])[1],
         mentions=("none",), keep=("table.md",)),
    # train (recipe checks happen before any weights; these need no GPU)
    Case("train: recipe is binary", "train", lambda t: ["train", "sft", "-c", str(_write(t, "r.yaml", BINARY)),
                                                         "--dry-run"], mentions=("r.yaml",)),
    Case("train: recipe deeply nested", "train",
         lambda t: ["train", "sft", "-c", str(_write(t, "r.yaml", "train: " + DEEP_JSON)), "--dry-run"],
         mentions=("r.yaml",)),
    Case("train: recipe is a directory", "train",
         lambda t: ["train", "sft", "-c", str((t / "r.yaml").mkdir() or t / "r.yaml"), "--dry-run"],
         mentions=("r.yaml", "directory")),
    Case("train: integer over 4,300 digits", "train",
         lambda t: ["train", "sft", "-c", str(_write(t, "r.yaml", (RECIPES / "tiny_sft.yaml").read_text()
                                                     .replace("max_steps: 300", f"max_steps: {BIG_INT}"))),
                    "--dry-run"], mentions=("r.yaml",)),
    Case("train: alias bomb in name:", "train",
         lambda t: ["train", "sft", "-c", str(_write(t, "r.yaml", (RECIPES / "tiny_sft.yaml").read_text()
                                                     .replace("name: tiny_sft", f"name: {BOMB}"))),
                    "--dry-run"], mentions=("r.yaml",), isolated=True),
    Case("train: a key given twice", "train",
         lambda t: ["train", "sft", "-c", str(_write(t, "r.yaml", (RECIPES / "tiny_sft.yaml").read_text()
                                                     .replace("  epochs: 1\n", "  epochs: 1\n  epochs: 3\n"))),
                    "--dry-run"], mentions=("r.yaml", "epochs", "twice")),
    Case("train: grpo.num_generations 0", "train", _recipe_set("grpo", "num_generations", 0, "tiny_grpo"),
         mentions=("grpo.num_generations",)),
    Case("train: NaN learning rate", "train", _recipe_set("train", "learning_rate", float("nan")),
         mentions=("train.learning_rate",)),
    Case("train: infinite learning rate", "train", _recipe_set("train", "learning_rate", float("inf")),
         mentions=("train.learning_rate",)),
    Case("train: negative epochs", "train", _recipe_set("train", "epochs", -1), mentions=("train.epochs",)),
    Case("train: negative max_length", "train", _recipe_set("train", "max_length", -5), mentions=("train.max_length",)),
    Case("train: LoRA rank 0", "train", _recipe_set("lora", "r", 0), mentions=("lora.r",)),
    Case("train: NaN warmup ratio", "train", _recipe_set("train", "warmup_ratio", float("nan")),
         mentions=("train.warmup_ratio",)),
    Case("train: negative grpo.max_completion_length", "train",
         _recipe_set("grpo", "max_completion_length", -1, "tiny_grpo"), mentions=("grpo.max_completion_length",)),
    Case("train: dry run on a split the real run finds empty", "train",
         lambda t: ["train", "sft", "-c", str(_recipe(t, lambda d: d["data"].update(split="test"))), "--dry-run",
                    "--data", str(_parquet(t))], mentions=("test",)),
    Case("train: --data is an empty folder", "train",
         lambda t: ["train", "sft", "-c", str(_recipe(t, lambda d: None)), "--dry-run", "--data", str(t / "empty")],
         mentions=("empty",)),
    Case("train-demo: --out is a file", "train",
         lambda t: ["train", "demo", "--out", str(_write(t, "d", "x"))], mentions=("--out",), isolated=True, budget=30, slow_means="silent wrong"),
    Case("train-demo: --sft-steps 0", "train", lambda t: ["train", "demo", "--out", str(t / "d"), "--sft-steps", "0"],
         mentions=("--sft-steps",), check=lambda t, r: "made the run folder" if (t / "d").exists() else None,
         isolated=True, budget=30, slow_means="silent wrong"),
    Case("train-demo: --eval-per-cell 0", "train",
         lambda t: ["train", "demo", "--out", str(t / "d"), "--eval-per-cell", "0"], mentions=("--eval-per-cell",),
         isolated=True, budget=30, slow_means="silent wrong"),
    Case("train-demo: --samples -5", "train",
         lambda t: ["train", "demo", "--out", str(t / "d"), "--samples", "-5"], mentions=("--samples",),
         isolated=True, budget=30, slow_means="silent wrong"),
    Case("train-demo: --data missing", "train",
         lambda t: ["train", "demo", "--out", str(t / "d"), "--data", str(t / "nodata")], mentions=("nodata",),
         isolated=True, budget=30, slow_means="silent wrong"),
    Case("train: unknown bundled recipe", "train", lambda t: ["train", "sft", "-c", "nope", "--dry-run"],
         mentions=("nope",)),
]


def counts(results: list[tuple[Case, str, str]]) -> dict[str, int]:
    out = dict.fromkeys(CATEGORIES, 0)
    for _, cat, _ in results:
        out[cat] += 1
    return out
