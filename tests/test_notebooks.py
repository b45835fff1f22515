"""The notebooks as a reader meets them: numbered in order, listed in 00's roadmap, no stale
widget state, and no pointer to a file a user of this repository does not have."""
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
# Files of the team's own workspace, outside the repository: a reader has none of them.
OUTSIDE = re.compile(r"DESIGN\.md|WIDGETS\.md|STYLE\.md|LAYOUT\.md|\.\./shared")


def _cells(path):
    return json.loads(path.read_text())["cells"]


def test_every_notebook_is_numbered_in_order_and_titled_with_its_number():
    numbers = [p.name[:2] for p in NOTEBOOKS]
    assert numbers == [f"{i:02d}" for i in range(len(NOTEBOOKS))], numbers
    for p in NOTEBOOKS:
        title = "".join(_cells(p)[0]["source"]).splitlines()[0]
        assert title.startswith(f"# {p.name[:2]} ·"), (p.name, title)


def test_the_overview_roadmap_lists_every_later_notebook():
    roadmap = "".join(_cells(ROOT / "notebooks" / "00_overview.ipynb")[0]["source"])
    listed = re.findall(r"^\| (\d\d) ", roadmap, flags=re.M)
    assert listed == [p.name[:2] for p in NOTEBOOKS[1:]]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_stale_widget_state_and_no_pointer_outside_the_repository(path):
    nb = json.loads(path.read_text())
    assert "widgets" not in nb["metadata"], "widget state is stored: re-execute with store_widget_state=False"
    text = "".join("".join(c["source"]) for c in nb["cells"])
    assert not OUTSIDE.search(text), OUTSIDE.search(text).group(0)


def test_the_package_points_to_nothing_outside_the_repository():
    for path in [*ROOT.glob("lart_mini/**/*.py"), *ROOT.glob("data_gen/**/*.py"), *ROOT.glob("tests/*.py"),
                 ROOT / "README.md"]:
        if path.name == Path(__file__).name:
            continue
        found = OUTSIDE.search(path.read_text())
        assert not found, f"{path.relative_to(ROOT)} mentions {found.group(0)}"
