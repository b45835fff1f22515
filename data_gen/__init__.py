"""data_gen: procedural articulated bodies with exact ground truth (a licence-free SMPL/AMASS stand-in).

Templates (`humanoid`), a shape space (`Shape`, `sample_shape`), a motion library
(`FAMILIES`, `sample_motion`), posing by linear blend skinning (`pose`) and supervised
triplets for motion transfer (`TripletConfig`, `make_triplet`, `TripletDataset`).
Metres, Y up, facing +Z, left = +X.
"""
from .dataset import SPLITS, Triplet, TripletConfig, TripletDataset, centre, make_triplet
from .domains import DOMAINS, Domain, domain
from .humanoid import RESOLUTIONS, humanoid
from .motions import FAMILIES, FPS, SEEN_FAMILIES, UNSEEN_FAMILIES, Motion, frame_times, sample_motion
from .pose import pose
from .render import render_grid
from .shapes import DISTRIBUTION, Shape, sample_shape, shaped_rest
from .skeleton import JOINT_NAMES, PARENTS, Skeleton
from .template import Template

__all__ = [
    "SPLITS", "Triplet", "TripletConfig", "TripletDataset", "centre", "make_triplet", "DOMAINS", "Domain", "domain",
    "RESOLUTIONS", "humanoid", "FAMILIES", "FPS", "SEEN_FAMILIES", "UNSEEN_FAMILIES", "Motion",
    "frame_times", "sample_motion", "pose", "render_grid", "DISTRIBUTION", "Shape", "sample_shape",
    "shaped_rest", "JOINT_NAMES", "PARENTS", "Skeleton", "Template",
]
