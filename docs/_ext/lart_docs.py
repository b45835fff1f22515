"""Two build-time adaptations that let the committed sources read well as a static site.

README links: the README is written for the repository root, and the landing page that
includes it lives in docs/. Its relative links and images are made root-relative ("/x"),
which Sphinx resolves against the source root (the repository), so they reach the same files.

Widgets: the notebooks are executed without widget state (store_widget_state=False), so a
pythreejs/ipywidgets output is only a model id that nothing can render without a kernel.
Each such output is replaced by one line saying where it works; the matplotlib still that
every 3-D result also has stays on the page.
"""
from __future__ import annotations

import re

from docutils import nodes

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
NOTE_CLASS = "lart-widget-note"
# [text](target) and ![alt](target) whose target has no scheme and is not an anchor or rooted
RELATIVE_LINK = re.compile(r"(\]\()(?![a-z][a-z0-9+.-]*:|#|/)([^)\s]+\))", re.I)


def _root_relative_readme_links(app, relative_path, parent_docname, content):
    if str(relative_path) == "README.md":
        content[0] = RELATIVE_LINK.sub(r"\1/\2", content[0])


def _widget_note() -> nodes.paragraph:
    para = nodes.paragraph(classes=[NOTE_CLASS])
    para += nodes.strong(text="Interactive 3D view")
    para += nodes.Text(": run this notebook (")
    para += nodes.literal(text="python3 bootstrap.py tutorial")
    para += nodes.Text(") to use it.")
    return para


def _replace_widget_outputs(app, doctree):
    # myst-nb keeps every mime type of an output in a "mime_bundle" container until a
    # post-transform picks one per builder; a bundle with a widget view is replaced whole,
    # so its text/plain repr ("VBox(children=...") is not shown either.
    def is_widget_bundle(node):
        return (isinstance(node, nodes.container) and node.get("nb_element") == "mime_bundle"
                and any(child.get("mime_type") == WIDGET_VIEW for child in node.children))

    for bundle in list(doctree.findall(is_widget_bundle)):
        bundle.replace_self(_widget_note())


def setup(app):
    app.connect("include-read", _root_relative_readme_links)
    app.connect("doctree-read", _replace_widget_outputs)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
