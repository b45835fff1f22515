"""Sphinx configuration of the lart_mini site (build: `python3 bootstrap.py docs`).

The source root is the repository itself, not docs/: the notebooks, README.md and the
pages the README links to are read where they are committed, so the site can never show a
stale copy. Only the files named in `include_patterns` become pages.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "lart_mini"
author = "lart_mini contributors"
root_doc = "docs/index"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # the docstrings are Google style (Args:, Returns:)
    "sphinx-mathjax-offline",  # MathJax served from _static, not a CDN
    "lart_docs",  # README links, widget outputs: see docs/_ext/lart_docs.py
]

include_patterns = ["docs/**.md", "notebooks/[0-9][0-9]_*.ipynb", "data_gen/COVERAGE.md", "benchmarks/full/bench.md",
                    "benchmarks/mirror_average.md", "benchmarks/self_correct.md", "benchmarks/rigid.md",
                    "benchmarks/rigid_other_domains.md", "benchmarks/via_rest.md", "benchmarks/via_rest_rounds.md",
                    "benchmarks/unposer.md", "benchmarks/rest_driver.md", "benchmarks/rest_driver_v2.md",
                    "benchmarks/drive_correct.md",
                    "benchmarks/mirror_best.md",
                    "benchmarks/explore_mild.md",
                    "benchmarks/rest_driver_mild.md",
                    "benchmarks/rest_driver_mild2.md",
                    "benchmarks/rest_driver_mild3.md",
                    "benchmarks/init_mix.md",
                    "benchmarks/learning_curve.md", "benchmarks/lineage_soup.md",
                    "benchmarks/where_errors.md", "benchmarks/twist_gain.md", "benchmarks/driving_turns.md",
                    "benchmarks/quadruped_longer.md", "benchmarks/head_attention.md"]
# Pruned before the walk looks inside them (.venv alone holds thousands of files).
exclude_patterns = [".venv", ".git", "docs/_build", "build", "runs", "data", "screenshots", ".cache", "**/__pycache__",
                    "**/.ipynb_checkpoints", "*.egg-info"]

# The notebooks are shown as committed: nbval proves that they run, and a build that
# re-executed them would be slow and could show other numbers than the committed ones.
nb_execution_mode = "off"
# myst-nb adds require.js and the widget manager from a CDN to pages with widget state;
# these notebooks carry none, and the site must not fetch anything, so never add them.
nb_ipywidgets_js = {}
nb_merge_streams = True  # a cell's prints in one block, as JupyterLab shows them
myst_enable_extensions = ["dollarmath"]  # the notebooks write their equations in $...$

autodoc_member_order = "bysource"  # the order of each package's __all__
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"  # no bare "x (int)" lines for dataclass fields
napoleon_google_docstring, napoleon_numpy_docstring = True, False
# LARTConfig groups its fields under these headings; each reads like an Args: section.
napoleon_custom_sections = [(name, "params_style") for name in
                            ("Sizes", "Variant flags", "Cost bounds", "Training loss", "Loss weights")]
# Docstrings write names and shapes in single backticks, Markdown-style: show them as code.
default_role = "literal"

html_theme = "furo"
html_title = "lart_mini"
html_copy_source = False  # the notebooks are the sources; no 4 MB copy under _sources
html_extra_path = ["_root"]  # an index.html at the site's root that forwards to docs/index.html
