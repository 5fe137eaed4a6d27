"""Fuzzing the real loaders of config YAML and episodes.jsonl: only RobosrError subclasses escape.

Two kinds of damage: structural (a value anywhere in a valid document replaced by an arbitrary YAML/JSON
value: wrong types, NaN, huge integers, control characters, nesting) and textual (bytes inserted, deleted
or replaced in a valid file).  A file that loads must also be sound: every scene graph of a loaded
config validates, so no damage is silently accepted as a task.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robosr.bench.parallel import load_episodes
from robosr.bench.runner import run_benchmark
from robosr.errors import RobosrError
from robosr.schema.validate import validate
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
SAMPLE_DOC = yaml.safe_load(sample_configs_path().read_text(encoding="utf-8"))
SAMPLE_BYTES = sample_configs_path().read_bytes()

_text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12)
_scalar = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True), _text,
    st.sampled_from(["red_cube1(in)blue_box", "blue_box(in)red_cube1", "ghost(on)table", "red_cube1\n",
                     "table", "x(under)table", "", "9" * 40]),
)
VALUES = st.recursive(_scalar, lambda kids: st.lists(kids, max_size=4) | st.dictionaries(_text, kids, max_size=4),
                      max_leaves=12)


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key/index path of a JSON-like document."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _paths(v, (*prefix, i))
    return out


def _replaced(doc: Any, path: tuple[Any, ...], value: Any) -> Any:
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(doc, dict):
        return {k: (_replaced(v, rest, value) if k == head else v) for k, v in doc.items()}
    return [(_replaced(v, rest, value) if i == head else v) for i, v in enumerate(doc)]


def _one_config_doc() -> dict[str, Any]:
    return {"configs": [SAMPLE_DOC["configs"][0], SAMPLE_DOC["configs"][3]]}


CONFIG_PATHS = _paths(_one_config_doc())


def _check_configs_file(path: Path) -> None:
    try:
        tasks = load_gsr_tasks(path)
    except RobosrError:
        return
    for t in tasks:
        assert validate(t.graph).ok, f"{t.id}: a loaded config holds an invalid scene graph"


@SETTINGS
@given(where=st.sampled_from(CONFIG_PATHS), value=VALUES)
def test_config_yaml_structural_damage(where: tuple[Any, ...], value: Any, tmp_path: Path) -> None:
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(_replaced(_one_config_doc(), where, value), allow_unicode=True), encoding="utf-8")
    _check_configs_file(p)


@SETTINGS
@given(edits=st.lists(st.tuples(st.integers(0, len(SAMPLE_BYTES) - 1), st.integers(0, 8), st.binary(max_size=6)),
                      min_size=1, max_size=4))
def test_config_yaml_byte_damage(edits: list[tuple[int, int, bytes]], tmp_path: Path) -> None:
    data = bytearray(SAMPLE_BYTES)
    for at, cut, insert in edits:
        data[at:at + cut] = insert
    p = tmp_path / "c.yaml"
    p.write_bytes(bytes(data))
    _check_configs_file(p)


@pytest.fixture(scope="module")
def episodes_lines(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    out = tmp_path_factory.mktemp("run")
    tasks = load_gsr_tasks(sample_configs_path())[:3]
    run_benchmark(tasks, "planner", mode="perturb", out_dir=out)
    return (out / "episodes.jsonl").read_text(encoding="utf-8").splitlines()


def _load(path: Path) -> None:
    with contextlib.suppress(RobosrError):
        load_episodes(path)


@SETTINGS
@given(data=st.data(), value=VALUES)
def test_episodes_structural_damage(episodes_lines: list[str], data: st.DataObject, value: Any,
                                    tmp_path: Path) -> None:
    line = data.draw(st.integers(0, len(episodes_lines) - 1))
    doc = json.loads(episodes_lines[line])
    where = data.draw(st.sampled_from(_paths(doc)))
    lines = list(episodes_lines)
    lines[line] = json.dumps(_replaced(doc, where, value), ensure_ascii=False)
    p = tmp_path / "episodes.jsonl"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    _load(p)


@SETTINGS
@given(data=st.data(), edits=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 8), st.binary(max_size=6)),
                                      min_size=1, max_size=4))
def test_episodes_byte_damage(episodes_lines: list[str], data: st.DataObject,
                              edits: list[tuple[float, int, bytes]], tmp_path: Path) -> None:
    raw = bytearray(("\n".join(episodes_lines) + "\n").encode("utf-8"))
    for frac, cut, insert in edits:
        at = int(frac * (len(raw) - 1))
        raw[at:at + cut] = insert
    p = tmp_path / "episodes.jsonl"
    p.write_bytes(bytes(raw))
    before = bytes(raw)
    _load(p)
    after = p.read_bytes()
    # a load may drop a torn last line, never anything else
    assert before.startswith(after), "load_episodes rewrote more than a torn last line"
