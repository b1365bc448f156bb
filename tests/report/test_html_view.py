"""`carve verify --html`: a counterexample as one self-contained page, checked in a real
headless Chromium (screenshots and the DOM after its script ran) and without one (the
statuses the page shows at each tick, rebuilt from the trace)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from carve.model.xml_loader import load_tree
from carve.report.html_view import STATUS_COLOURS, VIOLATION_COLOUR, render_html, statuses_per_tick
from carve.runtime.trace import Trace, TraceEvent, TraceStep, read_jsonl, render_text
from tests.cli import run_carve

ROOT = Path(__file__).parent.parent.parent
UNSAFE = [str(ROOT / "trees/unsafe/parallel_same_arm.xml"), str(ROOT / "trees/unsafe/parallel_same_arm.yaml")]
CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="needs Chromium on the PATH: apt-get install chromium")
WIDTH, HEIGHT = 1200, 900
#: A pixel has a colour when every channel is within this of it (a filled box is exact;
#: the margin only forgives colour management rounding).
TOLERANCE = 8

# The unsafe tree's counterexample (violated at tick 3), node by node (uid name: status
# at ticks 0 1 2 3); a node's status is the last stored status reported at or before a tick:
#   1 fetch        IDLE RUNNING RUNNING RUNNING
#   2 find_bottle  IDLE RUNNING SUCCESS SUCCESS
#   3 mark_found   IDLE IDLE    SUCCESS SUCCESS
#   4 go_kitchen   IDLE IDLE    RUNNING SUCCESS
#   5 grasp_twice  IDLE IDLE    IDLE    RUNNING
#   6 grasp_a      IDLE IDLE    IDLE    RUNNING
#   7 grasp_b      IDLE IDLE    IDLE    RUNNING
EXPECTED = {
    "fetch": ["IDLE", "RUNNING", "RUNNING", "RUNNING"],
    "find_bottle": ["IDLE", "RUNNING", "SUCCESS", "SUCCESS"],
    "mark_found": ["IDLE", "IDLE", "SUCCESS", "SUCCESS"],
    "go_kitchen": ["IDLE", "IDLE", "RUNNING", "SUCCESS"],
    "grasp_twice": ["IDLE", "IDLE", "IDLE", "RUNNING"],
    "grasp_a": ["IDLE", "IDLE", "IDLE", "RUNNING"],
    "grasp_b": ["IDLE", "IDLE", "IDLE", "RUNNING"],
}


@pytest.fixture(scope="module")
def unsafe(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Trace]:
    """The page and the trace ``carve verify --html --trace-out`` writes for the unsafe tree."""
    out = tmp_path_factory.mktemp("html")
    page, trace = out / "cex.html", out / "cex.jsonl"
    code, _, err = run_carve("verify", *UNSAFE, "--property", "resource_exclusion", "--html", str(page),
                             "--trace-out", str(trace))
    assert code == 1, err
    return page, read_jsonl(trace)


def _chromium(*args: str, profile: Path) -> subprocess.CompletedProcess[str]:
    assert CHROMIUM is not None
    # a profile of its own: two runs at once do not share (and lock) the default one
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
               f"--user-data-dir={profile}", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=180, check=True)


def _screenshot(page: Path, tick: int, tmp_path: Path) -> np.ndarray:
    shot = tmp_path / f"tick{tick}.png"
    _chromium(f"--screenshot={shot}", f"--window-size={WIDTH},{HEIGHT}", f"{page.as_uri()}#tick={tick}",
              profile=tmp_path / "profile")
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(shot) as image:
        assert image.format == "PNG" and image.size == (WIDTH, HEIGHT)
        return np.asarray(image.convert("RGB"), dtype=np.int16)


def _pixels(shot: np.ndarray, colour: str) -> int:
    target = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)], dtype=np.int16)
    return int((np.abs(shot - target).max(axis=2) <= TOLERANCE).sum())


@pytest.mark.browser
@needs_chromium
def test_the_screenshot_at_the_violating_tick_shows_the_violation_red_and_the_running_grasps(
        unsafe: tuple[Path, Trace], tmp_path: Path) -> None:
    shot = _screenshot(unsafe[0], 3, tmp_path)
    # tick 3: the red banner (about 380 x 45 px) and the flagged grasps' outlines
    assert _pixels(shot, VIOLATION_COLOUR) >= 3000
    # fetch, grasp_twice, grasp_a and grasp_b are RUNNING: four boxes of about 200 x 28 px
    assert _pixels(shot, STATUS_COLOURS["RUNNING"]) >= 8000
    # find_bottle, mark_found and go_kitchen are SUCCESS: three boxes
    assert _pixels(shot, STATUS_COLOURS["SUCCESS"]) >= 6000


@pytest.mark.browser
@needs_chromium
def test_the_screenshot_of_the_initial_state_has_no_red_and_only_idle_nodes(
        unsafe: tuple[Path, Trace], tmp_path: Path) -> None:
    shot = _screenshot(unsafe[0], 0, tmp_path)
    assert _pixels(shot, VIOLATION_COLOUR) == 0
    assert _pixels(shot, STATUS_COLOURS["RUNNING"]) == 0 and _pixels(shot, STATUS_COLOURS["SUCCESS"]) == 0
    assert _pixels(shot, STATUS_COLOURS["IDLE"]) >= 7 * 2000  # seven grey boxes


@pytest.mark.browser
@needs_chromium
def test_the_dom_after_the_script_ran_has_each_nodes_status_and_event_at_the_tick_of_the_url(
        unsafe: tuple[Path, Trace], tmp_path: Path) -> None:
    dom = _chromium("--dump-dom", f"{unsafe[0].as_uri()}#tick=3", profile=tmp_path / "profile").stdout
    assert 'data-tick="3"' in dom  # the page read the fragment
    boxes = {m.group("name"): m.group(0) for m in
             re.finditer(r'<div class="node[^"]*"[^>]*data-name="(?P<name>[^"]+)"[^>]*>', dom)}
    assert {name: re.search(r'data-status="(\w+)"', box).group(1)  # type: ignore[union-attr]
            for name, box in boxes.items()} == {name: statuses[3] for name, statuses in EXPECTED.items()}
    assert 'data-event="grasp_b:R"' in boxes["grasp_b"] and 'data-event="go_kitchen:S"' in boxes["go_kitchen"]
    assert "flagged" in boxes["grasp_a"] and "flagged" in boxes["grasp_b"]  # what the violation concerns
    assert "parallel_same_arm.xml:11" in boxes["grasp_a"]  # its XML line, shown on hover
    assert "grasp_a and grasp_b both hold right_arm" in dom


def test_the_status_of_each_node_at_each_tick_is_the_last_one_the_trace_reported(
        unsafe: tuple[Path, Trace]) -> None:
    trace = unsafe[1]
    tree = load_tree(UNSAFE[0])
    per_tick = statuses_per_tick(trace, (node.uid for node in tree.nodes))
    names = {node.uid: node.name for node in tree.nodes}
    assert {names[uid]: [tick[uid] for tick in per_tick] for uid in names} == EXPECTED
    # and the trace's text agrees: each leaf event of a tick line is the leaf's status then
    # (nothing in this trace finishes the tree, which would reset the statuses to IDLE)
    outcome = {"R": "RUNNING", "S": "SUCCESS", "F": "FAILURE", "H": "IDLE"}
    ticks = [line.split() for line in render_text(trace, tree).splitlines() if re.match(r"\s+\d+ [A-Z]+ ", line)]
    assert [int(words[0]) for words in ticks] == [1, 2, 3]
    by_name = {name: uid for uid, name in names.items()}
    for number, root, *events in ticks:
        assert per_tick[int(number)][1] == root
        for event in events:
            name, _, letter = event.partition(":")
            assert per_tick[int(number)][by_name[name]] == outcome[letter], (number, event)


def test_a_status_stays_until_the_trace_reports_another_and_unreported_nodes_are_idle() -> None:
    steps = (TraceStep(0), TraceStep(1, "RUNNING", statuses=((1, "RUNNING"), (2, "FAILURE"))),
             TraceStep(2, "RUNNING", passes=((TraceEvent(2, "b", "H"),),), statuses=((2, "IDLE"),)),
             TraceStep(3, "SUCCESS", statuses=((1, "SUCCESS"),)))
    per_tick = statuses_per_tick(Trace("t.xml", "T", steps=steps), (1, 2, 3))
    assert per_tick == [{1: "IDLE", 2: "IDLE", 3: "IDLE"}, {1: "RUNNING", 2: "FAILURE", 3: "IDLE"},
                        {1: "RUNNING", 2: "IDLE", 3: "IDLE"}, {1: "SUCCESS", 2: "IDLE", 3: "IDLE"}]


def test_the_page_is_self_contained_and_its_data_cannot_close_the_script(unsafe: tuple[Path, Trace]) -> None:
    tree = load_tree(UNSAFE[0])
    page = render_html(unsafe[1], tree, description="</script><script>alert(1)</script> & <!--")
    assert page.count("</script>") == 2  # the data's and the program's, none from the description
    assert "alert(1)" in page and "<script>alert(1)" not in page
    assert not re.search(r"(src|href)=\"?(https?:)?//", page)  # nothing fetched: no CDN, no network
    assert "default-src 'none'" in page


def test_many_trees_give_a_directory_with_a_page_per_tree_that_has_a_trace(tmp_path: Path) -> None:
    mission = [str(ROOT / "trees/fetch_bottle.xml"), str(ROOT / "properties/fetch_bottle.yaml")]
    code, _, err = run_carve("verify", *mission, *UNSAFE, "--html", str(tmp_path / "pages"), "--quiet")
    assert code == 1, err
    pages = sorted(p.name for p in (tmp_path / "pages").iterdir())
    assert [p.rsplit("_", 1)[-1] for p in pages] == ["bottle.xml.html", "arm.xml.html"]
    # the mission's first trace is mission_can_succeed's witness; the unsafe tree's a counterexample
    assert '"kind":"witness","tree"' in (tmp_path / "pages" / pages[0]).read_text()
    assert '"kind":"counterexample","tree"' in (tmp_path / "pages" / pages[1]).read_text()


def test_replay_writes_the_page_of_the_trace_it_replays(unsafe: tuple[Path, Trace], tmp_path: Path) -> None:
    trace = unsafe[0].with_suffix(".jsonl")
    code, out, err = run_carve("replay", str(trace), "--html", str(tmp_path / "replayed.html"))
    assert code == 0, err
    assert "violated at tick 3" in out
    assert '"property":"resource_exclusion"' in (tmp_path / "replayed.html").read_text()


def test_an_html_path_in_a_missing_directory_is_refused_before_verifying(tmp_path: Path) -> None:
    code, _, err = run_carve("verify", *UNSAFE, "--html", str(tmp_path / "missing" / "cex.html"))
    assert code == 2 and "--html" in err and "does not exist" in err
