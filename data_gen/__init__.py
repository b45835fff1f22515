"""data_gen: procedural articulated bodies with exact ground truth (a licence-free SMPL/AMASS stand-in).

Three bodies (`data_gen.bodies`: human, quadruped, hand), each reached through
`domain(name)`; the human's template (`humanoid`), shape space (`Shape`, `sample_shape`),
motion library (`FAMILIES`, `sample_motion`) and posing by linear blend skinning (`pose`)
are re-exported here as the default body. Supervised triplets for motion transfer
(`TripletConfig`, `make_triplet`, `TripletDataset`) for any body. Metres, Y up, facing +Z,
left = +X.
"""
from .bodies.human import (DISTRIBUTION, FAMILIES, JOINT_NAMES, PARENTS, RESOLUTIONS, SEEN_FAMILIES,
                           UNSEEN_FAMILIES, Motion, Shape, humanoid, pose, sample_motion, sample_shape, shaped_rest)
from .dataset import SPLITS, Triplet, TripletConfig, TripletDataset, centre, driving_rest, make_triplet
from .domains import DOMAINS, Domain, domain
from .motions import FPS, frame_times
from .render import render_grid
from .skeleton import Skeleton
from .template import Template

__all__ = [
    "SPLITS", "Triplet", "TripletConfig", "TripletDataset", "centre", "driving_rest", "make_triplet", "DOMAINS", "Domain",
    "domain", "RESOLUTIONS", "humanoid", "FAMILIES", "FPS", "SEEN_FAMILIES", "UNSEEN_FAMILIES", "Motion",
    "frame_times", "sample_motion", "pose", "render_grid", "DISTRIBUTION", "Shape", "sample_shape",
    "shaped_rest", "JOINT_NAMES", "PARENTS", "Skeleton", "Template",
]
