"""Motions, for any body: a named family of joint-angle trajectories with random parameters.

Each body (`data_gen.bodies.<name>.motions`) has a library of families, each a smooth
function of time (sums of sinusoids and smooth envelopes) that drives the body's anatomical
degrees of freedom within their ranges, split once into seen families (train, and test on
held-out parameter seeds) and unseen ones (test only); it subclasses `Motion` with that
library, its seen families, its DOF table and its `dofs_to_rotations` as class keywords,
and its `sample_motion` is that class's `Motion.sample`. Here: the generic `Motion`, its
random parameters (`Motion.sample`) and time at 30 fps (`frame_times`).

Dimensions: T frames, J joints.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, ClassVar

import numpy as np

from .explore import EXPLORE, dof_chains, explore_dofs, sample_explore

FPS = 30.0
#: Parameter ranges of a sampled motion: amplitude factor, frequency factor (x the family's typical frequency).
AMPLITUDE = (0.6, 1.0)
FREQUENCY = (0.8, 1.2)


@dataclass(frozen=True)
class Family:
    """A named motion family: its trajectory function and its typical frequency.

    Called as the function, with the typical parameters (amp 1, `freq`, phase 0, side +1)
    where none are given.

    Attributes:
        fn: t (T,) s, amp (x), freq (Hz), phase (rad), side (+1 left / -1 right) ->
            ({"joint.dof": (T,) radians}, root translation (T, 3) m).
        freq: the typical frequency, Hz (`Motion.sample` draws 0.8-1.2 x this).
    """

    fn: Callable
    freq: float

    @property
    def name(self) -> str:
        return self.fn.__name__

    @property
    def typical_params(self) -> dict:
        """amp 1, the typical `freq`, phase 0, side +1: what `Motion.typical` and a bare call use."""
        return {"amp": 1.0, "freq": self.freq, "phase": 0.0, "side": 1}

    def __call__(self, t: np.ndarray, **params):
        return self.fn(t, **{**self.typical_params, **params})


def family(freq: float) -> Callable[[Callable], Family]:
    """Decorator: a body's trajectory function becomes a `Family` with typical frequency `freq` (Hz)."""
    return lambda fn: Family(fn, float(freq))


@dataclass(frozen=True)
class Motion:
    """One sampled motion: a family and its parameters, evaluated at any times.

    A body subclasses it with its own data as class keywords, e.g.
    ``class Motion(generic.Motion, library=FAMILIES, seen=SEEN_FAMILIES, dof_table=DOFS,
    to_rotations=dofs_to_rotations, joints=(JOINT_NAMES, PARENTS))``.

    Attributes:
        family: the family's name, e.g. "walk".
        params: amplitude (x), frequency (Hz), phase (rad), side (+1 left / -1 right).
    """

    family: str
    params: dict = field(default_factory=dict)
    #: Family name -> `Family`.
    #:
    #: :meta hide-value:
    library: ClassVar[dict[str, Family]] = {}
    #: "joint.dof" -> (axis, (low, high) radians): what an exploring motion (data_gen.explore) moves.
    #:
    #: :meta hide-value:
    dof_table: ClassVar[dict] = {}
    #: The families `sample` draws from by default (train and the seen split).
    seen: ClassVar[tuple[str, ...]] = ()
    #: The DOF table's chains (`data_gen.explore.dof_chains`): what a synchronised exploring
    #: motion moves as one.
    chains: ClassVar[tuple[tuple[str, ...], ...]] = ()

    def __init_subclass__(cls, *, library: dict[str, Family], seen: tuple[str, ...], dof_table: dict,
                          to_rotations: Callable[[dict[str, np.ndarray], int], np.ndarray],
                          joints: tuple[tuple[str, ...], tuple[int, ...]], **kwargs):
        """joints: the body's joint names and parent indices (-1 for the root), as its template's."""
        super().__init_subclass__(**kwargs)
        cls.library, cls.seen, cls.dof_table = library, tuple(seen), dof_table
        cls.chains = dof_chains(dof_table, *joints)
        cls.to_rotations = staticmethod(to_rotations)

    @staticmethod
    def to_rotations(dofs: dict[str, np.ndarray], num_frames: int) -> np.ndarray:
        """The body's DOF trajectories -> joint rotations (T, J, 3, 3) (its `dofs_to_rotations`)."""
        raise NotImplementedError("a body's Motion subclass sets to_rotations")

    @classmethod
    def typical_freq(cls, family: str) -> float:
        """The family's typical frequency, Hz (its `Family.freq`)."""
        return cls.library[family].freq

    @classmethod
    def typical(cls, family: str, **params) -> "Motion":
        """The family at its typical parameters (amp 1, `typical_freq`, phase 0, side +1), with overrides."""
        return cls(family, {**cls.library[family].typical_params, **params})

    @classmethod
    def sample(cls, rng: np.random.Generator, families: tuple[str, ...] | None = None) -> Motion:
        """A random motion from one of `families` (default: `seen`): amplitude, speed, phase and side.

        `families` = (EXPLORE,) draws a training-only exploring motion instead (data_gen.explore).
        """
        families = cls.seen if families is None else families
        family = families[rng.integers(len(families))]
        if family == EXPLORE:
            return sample_explore(rng, cls)
        params = {
            "amp": float(rng.uniform(*AMPLITUDE)),
            "freq": float(cls.typical_freq(family) * rng.uniform(*FREQUENCY)),
            "phase": float(rng.uniform(0, 2 * np.pi)),
            "side": int(rng.choice([-1, 1])),
        }
        return cls(family, params)

    def dofs(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """DOF trajectories {"joint.dof": (T,) radians} at times (T,) seconds."""
        times = np.asarray(times, dtype=np.float64)
        if self.family == EXPLORE:
            return explore_dofs(times, self.dof_table, chains=self.chains, **self.params)
        return self.library[self.family](times, **self.params)[0]

    def root_translation(self, times: np.ndarray) -> np.ndarray:
        """Root translation (T, 3), metres, for the body's mean shape (`pose` scales it)."""
        times = np.asarray(times, dtype=np.float64)
        if self.family == EXPLORE:  # on the spot; the meshes are centred anyway
            return np.zeros((len(times), 3))
        return self.library[self.family](times, **self.params)[1]

    def rotations(self, times: np.ndarray) -> np.ndarray:
        """Joint rotations (T, J, 3, 3) at times (T,) seconds."""
        return self.to_rotations(self.dofs(times), len(times))


def raised_cosine(t: np.ndarray, freq: float, phase: float) -> np.ndarray:
    """0 -> 1 -> 0 once per period: 0.5 - 0.5 cos(2 pi freq t + phase), shape of t (the families' one-shot cycle)."""
    return 0.5 - 0.5 * np.cos(2 * np.pi * freq * t + phase)


def frame_times(num_frames: int, start: float = 0.0, step: int = 1) -> np.ndarray:
    """Times (T,) in seconds of `num_frames` frames at 30 fps, every `step`-th frame."""
    return start + np.arange(num_frames) * step / FPS
