"""The notebooks' viewers: pythreejs widgets (`widgets`) and their matplotlib stills (`stills`).

A live kernel drives the widgets; a reader without one (GitHub, a docs site) sees the still.
`import lart_mini.viz as viz` gives every viewer by name.
"""
from .common import COLOURS, vertex_normals
from .stills import correspondence_colours, still
from .widgets import body_explorer, mesh_object, scene_view, sequence_player, set_vertices

__all__ = ["COLOURS", "vertex_normals", "mesh_object", "set_vertices", "scene_view",
           "sequence_player", "body_explorer", "still", "correspondence_colours"]
