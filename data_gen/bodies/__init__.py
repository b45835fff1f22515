"""The bodies triplets are drawn from, one package each: `human`, `quadruped`, `hand`.

Every body package has the same files: `template.py` (its joint tree, the primitives of its
closed mesh and its resolutions), `shape.py` (its shape space: DISTRIBUTION, its Shape class,
`sample_shape`, `shaped_rest`, SCALE) and `motions.py` (its DOF table, motion families with
their seen / unseen split, its Motion subclass, `sample_motion`, `pose`); its `__init__.py`
exports the names `data_gen.domains` reads. The machinery they share (skinning, SDF
meshing, DOF composition, shape sampling, motions, posing, triplets) is `data_gen`'s own.
Use a body through `data_gen.domain(name)`; the packages load on first use.
"""
