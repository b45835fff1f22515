"""Mesh files in and out (meshio, export), input validation, and surface-quality measures.
"""
