"""The README's promises: its Python example runs, its commands are the ones bootstrap.py serves."""
import re
from pathlib import Path

import bootstrap

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_python_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks, "the README has no Python example"
    exec(compile(blocks[0], "README.md", "exec"), {})
    assert "x 1e-4" in capsys.readouterr().out


def test_the_commands():
    commands = re.findall(r"^python3 bootstrap\.py (\w+)", README, flags=re.M)
    assert commands == ["tutorial", "test", "docs"] == list(bootstrap.COMMANDS)
    assert bootstrap.main(["nonsense"]) == 2  # anything else prints the usage, installs nothing
