"""Set up lart_mini in ./.venv; open the tutorial, run the tests or build the site (standard library only).

    python3 bootstrap.py tutorial   # install, then JupyterLab on notebooks/ (or the demo);
                                    # further arguments go to JupyterLab (--no-browser, --port N)
    python3 bootstrap.py test       # install, then the whole test suite
    python3 bootstrap.py docs       # install, then the documentation site (docs/_build/html)

Installs the CPU build of torch by default; LART_TORCH=cuda takes PyPI's default build
instead (CUDA on Linux). Re-running skips the install while pyproject.toml is unchanged.
"""
from __future__ import annotations

import glob
import hashlib
import os
import socket
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PY = BIN / ("python.exe" if os.name == "nt" else "python")
TORCH = "torch==2.13.0"  # keep in step with pyproject.toml
CPU_INDEX = "https://download.pytorch.org/whl/cpu"
SITE = ROOT / "docs" / "_build" / "html"


def run(*cmd, **kw) -> int:
    print("+", " ".join(str(c) for c in cmd), flush=True)
    return subprocess.call([str(c) for c in cmd], **kw)


def reachable(host: str, port: int = 443, timeout: float = 3.0) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


def install() -> None:
    if not PY.exists():
        if run(sys.executable, "-m", "venv", VENV):
            sys.exit("bootstrap: could not create the virtual environment .venv")
    stamp = VENV / ".lart_mini_installed"
    want = hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()
    if stamp.exists() and stamp.read_text() == want:
        return
    torch_cmd = [PY, "-m", "pip", "install", TORCH]
    # The CPU index serves a small CPU-only wheel; PyPI's Linux wheel bundles CUDA (GBs).
    # Where the index cannot be reached, pip's own configuration decides.
    if os.environ.get("LART_TORCH", "cpu") == "cpu" and reachable("download.pytorch.org"):
        torch_cmd += ["--extra-index-url", CPU_INDEX]
    if run(*torch_cmd) or run(PY, "-m", "pip", "install", "-e", f"{ROOT}[dev]"):
        sys.exit("bootstrap: pip install failed (see above)")
    stamp.write_text(want)


def tutorial_command(extra: list[str] = ()) -> list:
    """The command `tutorial` runs: JupyterLab on notebooks/ (as root, with --allow-root)."""
    if not glob.glob(str(ROOT / "notebooks" / "*.ipynb")):
        return [BIN / "lart-mini", "demo"]
    cmd = [BIN / "jupyter", "lab", ROOT / "notebooks", *extra]
    # JupyterLab refuses to start as root (most containers and cloud notebooks run as root).
    if hasattr(os, "geteuid") and os.geteuid() == 0 and "--allow-root" not in extra:
        print("bootstrap: running as root, so JupyterLab gets --allow-root", flush=True)
        cmd.append("--allow-root")
    return cmd


def tutorial(extra: list[str] = ()) -> int:
    return run(*tutorial_command(extra))


def test() -> int:
    # --durations: the slowest tests and notebooks in the log, for keeping CI under 30 minutes.
    rc = run(PY, "-m", "pytest", "-p", "no:cacheprovider", "--durations=15", ROOT / "tests", cwd=ROOT)
    if rc == 5:
        print("bootstrap: pytest collected no tests: that is a failure, not a pass")
        return 1
    notebooks = sorted(glob.glob(str(ROOT / "notebooks" / "*.ipynb")))
    if rc == 0 and notebooks:
        sanitize = ROOT / "notebooks" / "nbval_sanitize.cfg"
        extra = ["--nbval-sanitize-with", sanitize] if sanitize.exists() else []
        rc = run(PY, "-m", "pytest", "-p", "no:cacheprovider", "--durations=15", "--nbval", "--nbval-current-env",
                 *extra, *notebooks, cwd=ROOT)
    return rc


def docs_command(out: Path = SITE, python: Path = PY, source: Path = ROOT) -> list:
    """The command `docs` runs: Sphinx over the repository (conf.py in docs/), warnings as errors."""
    # -E: autodoc does not notice a changed docstring, so a reused environment could keep
    # an API page stale; a fresh read of everything costs seconds.
    return [python, "-m", "sphinx", "-W", "-E", "-b", "html", "-c", source / "docs", source, out]


def docs() -> int:
    rc = run(*docs_command())
    if rc == 0:
        print(f"bootstrap: the site is built; open {(SITE / 'index.html').as_uri()} in a browser")
    return rc


COMMANDS = {"tutorial": tutorial, "test": test, "docs": docs}


def main(argv: list[str]) -> int:
    # `tutorial` passes any further arguments to JupyterLab (e.g. --no-browser --port 8899)
    if not argv or argv[0] not in COMMANDS or (argv[0] != "tutorial" and len(argv) > 1):
        print(__doc__)
        return 2
    install()
    return tutorial(argv[1:]) if argv[0] == "tutorial" else COMMANDS[argv[0]]()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
