"""A domain and task a user writes (no Python) work end to end: check, plan (A* and Fast Downward),
pddl, bench domain and data build, in-process through ``robosr.cli.main.main``."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from robosr.cli.main import main

DOMAIN = """\
format: robosr.domain
version: 1
name: sorting
description: sort things into bins, with the light on
relations:
  on: {kind: location}
  in: {kind: location}
states:
  lit: {}
categories:
  bin: {container: true, movable: false}
  lamp: {movable: false, affords: [switchable]}
actions:
  drop:
    params: {x: {affordance: [movable]}, y: {category: [bin], reason: not_a_bin, message: "{y!r} is not a bin"}}
    syntax: ["drop {x} in|into {y}"]
    pre:
      - require: {fact: [lit, lamp]}
        reason: dark
        message: "too dark to find {y!r}; switch the lamp on"
      - require: {not: {fact: [in, $x, $y]}}
        reason: already_there
        message: "{x!r} is already in {y!r}"
    effects: [{place: [$x, in, $y]}]
  switch:
    params: {l: {affordance: [switchable]}}
    syntax: ["switch on {l}"]
    pre: [{require: {not: {fact: [lit, $l]}}, reason: already_on, message: "{l!r} is already on"}]
    effects: [{add: [lit, $l]}]
"""

TASK = """\
format: robosr.domain_task
version: 1
id: sort_two
instruction: put the apple in the fruit bin and the bolt in the metal bin
optimal: 3
scene:
  objects:
    - {id: table, category: table}
    - {id: lamp, category: lamp}
    - {id: fruit_bin, category: bin}
    - {id: metal_bin, category: bin}
    - {id: apple, category: fruit}
    - {id: bolt, category: part}
  relations: [[apple, on, table], [bolt, on, table], [fruit_bin, on, table], [metal_bin, on, table], [lamp, on, table]]
goal: in(apple, fruit_bin) & in(bolt, metal_bin)
"""


@pytest.fixture
def files(tmp_path: Path) -> tuple[Path, Path]:
    d = tmp_path / "sorting.yaml"
    d.write_text(DOMAIN)
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    (tasks / "sort_two.yaml").write_text(TASK)
    return d, tasks


def test_user_domain_end_to_end(files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    domain, tasks = files
    assert main(["domain", "check", str(domain), "--tasks", str(tasks)]) == 0
    assert "domain 'sorting' (domain:sorting): 2 actions" in capsys.readouterr().out

    assert main(["plan", "--domain", str(domain), "--task", str(tasks / "sort_two.yaml"), "--json"]) == 0
    row = json.loads(capsys.readouterr().out.strip())
    assert row["status"] == "solved" and row["length"] == 3 and row["profile"] == "domain:sorting"
    assert row["plan"][0] == "switch on lamp" and set(row["plan"][1:]) == {"drop apple in fruit_bin",
                                                                          "drop bolt in metal_bin"}

    out = tmp_path / "pddl"
    assert main(["pddl", "--domain", str(domain), "--task", str(tasks), "--out", str(out)]) == 0
    text = (out / "domain.pddl").read_text()
    assert "(:action drop" in text and "(:action switch" in text and (out / "sort_two.pddl").is_file()

    bench = tmp_path / "bench"
    assert main(["bench", "domain", "--domain", str(domain), "--tasks", str(tasks), "--agent", "planner",
                 "--out", str(bench)]) == 0
    summary = json.loads((bench / "summary.json").read_text())  # the standard runner's summary
    assert summary["format"] == "robosr.bench.summary" and summary["profile"] == "domain:sorting"
    assert summary["overall"]["success_rate"] == 1.0 and summary["overall"]["mean_executed"] == 3
    assert sum(summary["overall"]["refusals"].values()) == 0 and (bench / "table.md").is_file()
    episode = json.loads((bench / "episodes.jsonl").read_text().splitlines()[0])
    assert episode["format"] == "robosr.episode" and episode["strict_success"]
    assert [s["status"] for s in episode["steps"]] == ["executed"] * 3 + ["end"]
    assert main(["bench", "domain", "--domain", str(domain), "--tasks", str(tasks), "--agent", "planner",
                 "--out", str(bench)]) == 0  # resumed: nothing to run again
    assert len((bench / "episodes.jsonl").read_text().splitlines()) == 1
    capsys.readouterr()

    data = tmp_path / "data"  # the data engine's own build (shards, manifest, card) with the domain source
    assert main(["data", "build", "--domain", str(domain), "--tasks", str(tasks), "--out", str(data),
                 "--samples", "30"]) == 0
    pq = pytest.importorskip("pyarrow.parquet")
    rows = [r for f in sorted((data / "data").glob("*.parquet")) for r in pq.read_table(f).to_pylist()]
    assert len(rows) == 30 and {r["task_type"] for r in rows} == {"next_action", "forward", "inverse", "goal_interp"}
    assert {r["reference"] for r in rows if r["task_type"] == "goal_interp"} == {
        "in(apple, fruit_bin) & in(bolt, metal_bin)"}
    first = next(r for r in rows if r["task_type"] == "next_action")
    assert "'drop X in|into Y'" in first["messages"][0]["content"]
    assert "dark: too dark to find 'Y'; switch the lamp on" in first["messages"][0]["content"]
    assert json.loads(first["goal"])["domain"] == str(domain.resolve())
    assert any(r["reference"].startswith("refused (dark)") for r in rows if r["task_type"] == "forward") or \
        any(r["reference"].startswith("+ lit(lamp)") for r in rows if r["task_type"] == "forward")
    capsys.readouterr()
    assert main(["data", "verify", str(data)]) == 0
    assert "all samples verified" in capsys.readouterr().out


@pytest.mark.planning
@pytest.mark.skipif(not all(importlib.util.find_spec(m) for m in ("unified_planning", "up_fast_downward")),
                    reason="needs unified-planning + up-fast-downward (robosr[planning])")
def test_user_domain_with_fast_downward(files: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    domain, tasks = files
    assert main(["plan", "--domain", str(domain), "--task", str(tasks), "--engine", "fd", "--json"]) == 0
    row = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert row["length"] == 3 and row["plan"][0] == "switch on lamp"


def test_user_domain_errors_name_the_file(files: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    domain, tasks = files
    domain.write_text(DOMAIN.replace("    syntax: [\"switch on {l}\"]", "    sintax: [\"switch on {l}\"]"))
    assert main(["plan", "--domain", str(domain), "--task", str(tasks)]) == 2
    err = capsys.readouterr().err
    assert str(domain) in err and "$.actions.switch: unknown key 'sintax'" in err


def test_shipped_gsr_domain_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--domain gsr``: GSR-bench's semantics as a domain file, its example tasks planned and benched;
    PDDL export is refused with the reason (capacities need counting), not written wrong."""
    assert main(["domain", "list"]) == 0
    assert "gsr" in capsys.readouterr().out
    assert main(["plan", "--domain", "gsr", "--json"]) == 0
    rows = {r["task"]: r for r in map(json.loads, capsys.readouterr().out.strip().splitlines())}
    assert set(rows) == {"gsr/drawer", "gsr/drop_in", "gsr/lid_box", "gsr/plate"}
    assert all(r["status"] == "solved" and r["length"] == r["optimal"] and r["profile"] == "domain:gsr"
               for r in rows.values())
    assert rows["gsr/plate"]["plan"] == ["move plate in red_box", "move red_mug1 in plate"]  # contents left behind

    assert main(["pddl", "--domain", "gsr", "--out", str(tmp_path / "pddl")]) != 0
    assert "'fewer' condition cannot be written in PDDL" in capsys.readouterr().err
    assert not (tmp_path / "pddl" / "domain.pddl").exists()

    bench = tmp_path / "bench"
    assert main(["bench", "domain", "--domain", "gsr", "--agent", "goal-planner", "--out", str(bench)]) == 0
    summary = json.loads((bench / "summary.json").read_text())
    assert summary["profile"] == "domain:gsr" and summary["overall"]["success_rate"] == 1.0
    episodes = [json.loads(line) for line in (bench / "episodes.jsonl").read_text().splitlines()]
    assert all(e["strict_success"] and sum(s["status"] == "executed" for s in e["steps"]) == rows[e["task_id"]]["optimal"]
               for e in episodes)  # optimal: efficiency 1.0
    capsys.readouterr()
