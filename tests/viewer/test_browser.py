"""The report in a real headless browser (Debian ``chromium`` + ``chromium-driver`` through selenium).

Skipped, with the reason, where selenium or the browser is not installed; ``.ci/run`` installs both.
Set ``ROBOSR_VIEWER_SCREENSHOT=/some/path.png`` to keep the screenshot.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from robosr.schema.wire import to_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.viewer import build_report
from robosr.viewer.runs import load_run
from robosr.viewer.scene import scene_svg

webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (pip install 'robosr[viewer]')")
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.support.ui import Select, WebDriverWait  # noqa: E402

BROWSER = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
DRIVER = shutil.which("chromedriver")
if BROWSER is None or DRIVER is None:
    pytest.skip("chromium and chromedriver are not installed (apt-get install chromium chromium-driver)",
                allow_module_level=True)


@pytest.fixture(scope="module")
def driver() -> Iterator[Any]:
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,1000"):
        opts.add_argument(arg)
    opts.binary_location = BROWSER
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(DRIVER), options=opts)
    d.set_page_load_timeout(60)
    yield d
    d.quit()


def _open(driver: Any, page: Path) -> None:
    driver.get(page.resolve().as_uri())
    WebDriverWait(driver, 20).until(lambda d: d.execute_script("return document.body.dataset.ready === '1'"))


def _errors(driver: Any) -> list[dict[str, Any]]:
    return [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]


def _rows(driver: Any) -> list[Any]:
    return driver.find_elements(By.CSS_SELECTOR, "#episode-list tr.ep")


def _open_episode(driver: Any, row: Any) -> None:
    before = driver.execute_script("return document.getElementById('episode-view').dataset.loaded || ''")
    row.click()
    WebDriverWait(driver, 20).until(
        lambda d: (d.execute_script("return document.getElementById('episode-view').dataset.loaded || ''") != before))


def test_report_renders_filters_and_timelines(driver: Any, sample_runs: dict[str, Path], tmp_path: Path) -> None:
    page = build_report([sample_runs["random"]], tmp_path / "report.html")
    rows = load_run(sample_runs["random"]).rows
    _open(driver, page)
    assert len(driver.find_elements(By.CSS_SELECTOR, "#summary-table td.cell")) == 9
    assert len(_rows(driver)) == len(rows) == 9

    # a failure filter shows exactly the episodes of that category
    fails = [r["failure"] for r in rows if r["failure"]]
    pick = max(set(fails), key=fails.count)
    if fails.count(pick) == len(rows):
        pick = "-"
    Select(driver.find_element(By.ID, "f-failure")).select_by_value(pick)
    want = sum(1 for r in rows if (r["failure"] == pick if pick != "-" else not r["failure"]))
    assert len(_rows(driver)) == want != len(rows)
    driver.find_element(By.ID, "f-reset").click()
    assert len(_rows(driver)) == 9
    driver.find_element(By.CSS_SELECTOR, "#summary-table td.cell[data-cell='SAS/general']").click()  # cell filter
    shown = _rows(driver)
    assert len(shown) == 1 and "SAS Medium" in shown[0].text
    driver.find_element(By.ID, "f-search").send_keys("drawer")  # no SAS/general instruction names a drawer?
    assert len(_rows(driver)) == sum(1 for r in rows if r["cell"] == "SAS/general" and "drawer" in r["instruction"].lower())
    driver.find_element(By.ID, "f-reset").click()

    # an episode's timeline: one card per turn plus the final state, each with a scene picture
    longest = max(range(len(rows)), key=lambda i: rows[i]["steps"])
    _open_episode(driver, _rows(driver)[longest])
    cards = driver.find_elements(By.CSS_SELECTOR, "#episode-view .timeline .step")
    assert len(cards) == rows[longest]["steps"] + 1
    assert len(driver.find_elements(By.CSS_SELECTOR, "#episode-view .timeline svg.scene")) == len(cards)
    refused = driver.find_elements(By.CSS_SELECTOR, ".step[data-status='refused'] .why")
    assert refused and refused[0].text.strip()  # refusal reasons are shown
    assert not _errors(driver), _errors(driver)

    png = driver.get_screenshot_as_png()
    _check_not_blank(png)
    keep = os.environ.get("ROBOSR_VIEWER_SCREENSHOT")
    if keep:
        Path(keep).write_bytes(png)


def _check_not_blank(png: bytes) -> None:
    import io

    from PIL import Image, ImageStat

    img = Image.open(io.BytesIO(png)).convert("RGB")
    assert img.size[0] >= 800 and img.size[1] >= 600
    stat = ImageStat.Stat(img.convert("L"))
    assert stat.stddev[0] > 20, f"screenshot looks blank (grey stddev {stat.stddev[0]:.1f})"
    assert len(img.getcolors(1 << 24) or []) > 50  # text, badges and coloured cells, not a flat page


def test_perturbations_and_two_runs_side_by_side(driver: Any, sample_runs: dict[str, Path], tmp_path: Path) -> None:
    page = build_report([sample_runs["random"], sample_runs["interp"]], tmp_path / "compare.html")
    _open(driver, page)
    assert len(driver.find_elements(By.CSS_SELECTOR, "#summary-table tr")) == 3  # header + two runs
    first = _rows(driver)[0]
    assert first.text.rstrip().endswith("outcome")  # differing episodes first
    Select(driver.find_element(By.ID, "f-diff")).select_by_value("same")
    assert len(_rows(driver)) == 0
    Select(driver.find_element(By.ID, "f-diff")).select_by_value("")
    interp = load_run(sample_runs["interp"]).rows
    perturbed = next(r for r in interp if r["perturbations"])
    for row in _rows(driver):
        if row.text.startswith(str(perturbed["number"]) + " "):
            _open_episode(driver, row)
            break
    views = driver.find_elements(By.CSS_SELECTOR, "#episode-view .episode")
    assert len(views) == 2
    perts = views[1].find_elements(By.CSS_SELECTOR, ".pert")  # perturbations are shown in the interpreter's run
    assert len(perts) == perturbed["perturbations"]
    assert all("acted on" in p.text for p in perts)  # and where the agent acted on the displaced object again
    assert views[1].find_elements(By.CSS_SELECTOR, "svg.scene .changed")  # and the change they made
    assert not _errors(driver), _errors(driver)


def test_browser_draws_the_same_svg_as_python(driver: Any, sample_runs: dict[str, Path], tmp_path: Path) -> None:
    page = build_report([sample_runs["interp"]], tmp_path / "report.html")
    _open(driver, page)
    graphs = [(*to_wire(t.graph), []) for t in load_gsr_tasks(sample_configs_path())]
    docs = [json.loads(ln) for ln in (sample_runs["interp"] / "episodes.jsonl").read_text().splitlines()]
    for d in docs:  # real observations, with a change highlighted
        graphs.append((d["final_nodes"], d["final_edges"], [m[0] for m in d["moved"]]))
    graphs.append((["table", "a", "b", "red_cube1"], ["a(on)b", "b(on)a", "red_cube1(in)hand", "x(out)table"], ["a"]))
    for nodes, edges, changed in graphs:
        js = driver.execute_script("return robosrScene.sceneSvg(arguments[0], arguments[1], arguments[2]);",
                                   nodes, edges, changed)
        assert js == scene_svg(nodes, edges, changed)


def test_hostile_text_is_shown_not_run(driver: Any, sample_runs: dict[str, Path], tmp_path: Path) -> None:
    evil = "</script><img src=x onerror=\"window.pwned=1\"> & <b>bold</b>\u2028"
    lines = (sample_runs["random"] / "episodes.jsonl").read_text(encoding="utf-8").splitlines()
    docs = [json.loads(ln) for ln in lines]
    docs[0]["instruction"] = evil
    docs[0]["steps"][0]["reply"] = evil
    run = tmp_path / "evil"
    run.mkdir()
    (run / "episodes.jsonl").write_text("".join(json.dumps(d) + "\n" for d in docs), encoding="utf-8")
    page = build_report([run], tmp_path / "evil.html")
    _open(driver, page)
    _open_episode(driver, _rows(driver)[0])
    assert driver.execute_script("return window.pwned === undefined")
    assert evil.strip("\u2028") in driver.find_element(By.CSS_SELECTOR, "#episode-view .instruction").text
    assert not driver.find_elements(By.CSS_SELECTOR, "#episode-view img, #episode-list b")
    assert not _errors(driver), _errors(driver)
