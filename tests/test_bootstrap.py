"""The README's tutorial command as a newcomer runs it: it starts, serves the notebooks, stops cleanly."""
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import bootstrap  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_tutorial_command_adds_allow_root_only_for_root(monkeypatch):
    monkeypatch.setattr(os, "geteuid", lambda: 0)
    assert "--allow-root" in bootstrap.tutorial_command(["--no-browser"])
    monkeypatch.setattr(os, "geteuid", lambda: 1000)
    assert "--allow-root" not in bootstrap.tutorial_command(["--no-browser"])


def test_every_command_is_in_the_usage_and_only_tutorial_takes_arguments():
    for name in bootstrap.COMMANDS:
        assert f"python3 bootstrap.py {name}" in bootstrap.__doc__
    # checked before anything is installed: a wrong command line costs nothing
    assert bootstrap.main(["docs", "--port", "1"]) == 2
    assert bootstrap.main(["test", "tests/test_model.py"]) == 2


def test_docs_builds_into_the_ignored_folder_with_warnings_as_errors():
    cmd = [str(c) for c in bootstrap.docs_command()]
    assert "-W" in cmd and cmd[cmd.index("-c") + 1] == str(bootstrap.ROOT / "docs")
    assert cmd[-2:] == [str(bootstrap.ROOT), str(bootstrap.SITE)]  # the repository is the source root
    assert "/docs/_build/" in (bootstrap.ROOT / ".gitignore").read_text().splitlines()


@pytest.mark.skipif(not (bootstrap.BIN / "jupyter").exists(), reason="needs the bootstrap's .venv")
def test_tutorial_serves_the_notebooks_and_stops_cleanly(tmp_path):
    port, token = _free_port(), "lart-mini-test"
    env = {**os.environ, "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"), "JUPYTER_CONFIG_DIR": str(tmp_path / "config")}
    # exactly the README's command, with the flags a headless run needs
    proc = subprocess.Popen([sys.executable, str(ROOT / "bootstrap.py"), "tutorial", "--no-browser",
                             f"--ServerApp.port={port}", f"--IdentityProvider.token={token}",
                             "--ServerApp.ip=127.0.0.1"],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        listing, deadline = None, time.time() + 120
        while listing is None and time.time() < deadline and proc.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/contents?token={token}", timeout=5) as r:
                    listing = json.load(r)
            except OSError:
                time.sleep(1)
        assert proc.poll() is None, proc.stdout.read().decode(errors="replace")[-3000:]
        assert listing is not None, "the server did not answer within 120 s"
        served = {item["name"] for item in listing["content"]}
        expected = {p.name for p in (ROOT / "notebooks").glob("*.ipynb")}
        assert expected and expected <= served
    finally:
        # SIGTERM to the whole session: bootstrap and the JupyterLab it started
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            code = proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            raise
    out = proc.stdout.read().decode(errors="replace")
    assert "Running as root is not recommended" not in out
    assert code in (0, -signal.SIGTERM), out[-3000:]
