"""Run plots: fixed colours per failure category, titles naming the run, a note instead of empty axes."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from robosr.bench.palette import FAILURE_COLOURS, colour
from robosr.bench.report import build_summary, cell_label, plot_title, write_plots
from robosr.bench.runner import run_benchmark
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

pytest.importorskip("matplotlib")
from PIL import Image  # matplotlib depends on pillow


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    return tuple(int(hex_colour[i:i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]


def _colours(png: Path) -> set[tuple[int, int, int]]:
    img = Image.open(png).convert("RGB")
    return {c for _, c in img.getcolors(1 << 24) or []}


@pytest.fixture(scope="module")
def failing_summary(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("plots")
    return run_benchmark(load_gsr_tasks(sample_configs_path()), "random", {"seed": 3}, mode="feedback", out_dir=out)


def test_category_colours_do_not_depend_on_which_categories_occur(failing_summary: dict, tmp_path: Path) -> None:
    present = [k for k, v in failing_summary["overall"]["failures"].items() if v]
    assert len(present) >= 2
    keep, drop = present[-1], present[0]
    only = copy.deepcopy(failing_summary)  # the same run with the first category's episodes gone
    for group in only["suites"].values():
        group["failures"][drop] = 0
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    write_plots(tmp_path / "a", failing_summary)
    write_plots(tmp_path / "b", only)
    a, b = _colours(tmp_path / "a" / "failures_per_suite.png"), _colours(tmp_path / "b" / "failures_per_suite.png")
    assert _rgb(colour(keep)) in a and _rgb(colour(keep)) in b
    assert _rgb(colour(drop)) in a and _rgb(colour(drop)) not in b
    assert len(set(FAILURE_COLOURS.values())) == len(FAILURE_COLOURS)


def test_no_failures_gives_a_note_not_empty_bars(tmp_path: Path) -> None:
    s = run_benchmark(load_gsr_tasks(sample_configs_path())[:2], "planner", {}, out_dir=tmp_path)
    assert not any(s["overall"]["failures"].values())
    write_plots(tmp_path, s)
    found = _colours(tmp_path / "failures_per_suite.png")
    saturated = [c for c in FAILURE_COLOURS.values() if len(set(_rgb(c))) > 1]  # greys occur in antialiased text
    assert not any(_rgb(c) in found for c in saturated)


def test_titles_and_labels_name_run_instructions_levels_and_n(failing_summary: dict) -> None:
    t = plot_title(failing_summary)
    assert t == "random · feedback · original instructions · n=9"
    para = dict(failing_summary, config=dict(failing_summary["config"], instructions="/x/paraphrases.json"))
    assert "instructions paraphrases.json" in plot_title(para)
    assert cell_label("SAS/complex", 20) == "SAS\nDifficult\nn=20"
    assert build_summary([], {"agent": "a", "privileged": True, "mode": "reference", "seed": 0})["overall"]["n"] == 0
