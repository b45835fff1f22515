"""A training-only motion source that sweeps the whole pose space: smooth random DOF trajectories.

The named families (each body's FAMILIES, data_gen.bodies) are a small library of movements;
held-out families (the human's bow flexes the pelvis to 0.8 rad, kick takes the ankle to
-0.5) leave the poses the seen families make, and a model trained on those alone is asked
to extrapolate. NPT trained on random SMPL poses for this reason. Here a motion of the
"explore" family moves a random half of the domain's degrees of freedom, each on its own
sum of three low-frequency sinusoids around a random centre, with a random reach of up to
the DOF's whole anatomical range, clipped to that range. So every angle of every DOF, and
combinations no family makes, appear in training, while no named unseen family does.

`TripletConfig(explore_prob=p)` mixes it into the train split (p of the samples), and
`TripletConfig(explore_mild=q)` scales q of the exploring motions towards rest by a random
factor (`scale`): at full reach these poses lie far from any test split's (the target left
as it is errs 711 x 1e-4 PMD on the human's exploring training samples, 109 on its seen
families' training samples; 133 and 16 for the quadruped), so a small model spends its
capacity there. The unscaled remainder keeps every range reached (rest, 0, lies within every
DOF's range, so a scaled motion's range is inside the unscaled one's).

Independent DOFs rarely add up along a chain: the quadruped's head_turn turns neck1, neck2
and the head together by up to 1.4 rad in all, a sum that exceeds 0.6 rad in 64% of its
frames but in 3% of the training frames (explore_prob 0.5, explore_mild 0.75), though each
DOF's range is covered. `TripletConfig(explore_sync=r)` draws r of the exploring motions
synchronised (`sync`): each chain (`dof_chains`: a joint's DOF of a kind and its parent's
DOF of the same kind, e.g. the neck's and the head's turn, a finger's three flexions; joined
through parents, so a chain may branch: the hand's wrist flexion joins every finger's) moves
as one, every DOF of it at the same fraction of its own range at every instant, so a chain
bends, turns or curls through its whole reach. The ranges stay the DOFs' own.

Dimensions: T frames.
"""
from __future__ import annotations

import numpy as np

#: The family name of an exploring motion (no domain's FAMILIES holds it: it is no test split).
EXPLORE = "explore"
ACTIVE = 0.5               # probability that a DOF moves in a motion (else it stays at 0, rest)
FREQUENCY = (0.15, 0.9)    # Hz; the seen families lie in 0.3-1.6 Hz
HARMONICS = 3
_SYNC_STREAM = 1  # seed-sequence tag of a synchronised motion's draws (the plain ones use the bare seed)


def dof_chains(table: dict, names: tuple[str, ...], parents: tuple[int, ...]) -> tuple[tuple[str, ...], ...]:
    """The DOF table's chains: "joint.kind" joins its parent joint's "parent.kind" where the table has both.

    Args:
        table: "joint.dof" -> (axis, (low, high) radians).
        names, parents: the skeleton's joint names and parent indices (-1 for the root).
    Returns: the chains, each a tuple of DOF names from the root end; every DOF of the table
        lies in exactly one (most alone), in the table's order of each chain's first DOF.
    """
    parent_of = {n: (names[p] if p >= 0 else None) for n, p in zip(names, parents)}

    def first(dof: str) -> str:
        joint, kind = dof.split(".", 1)
        up = f"{parent_of.get(joint)}.{kind}"
        return first(up) if up in table else dof

    chains: dict[str, list[str]] = {}
    for dof in table:
        chains.setdefault(first(dof), []).append(dof)
    # from the root end: a parent precedes its child in the skeleton
    depth = {n: 0 if p < 0 else None for n, p in zip(names, parents)}
    for n, p in zip(names, parents):
        if p >= 0:
            depth[n] = depth[names[p]] + 1
    return tuple(tuple(sorted(c, key=lambda d: depth[d.split(".", 1)[0]])) for c in chains.values())


def _wave(rng: np.random.Generator, t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """A sum of HARMONICS sinusoids around a random centre, with a random reach, clipped to [lo, hi]: (T,)."""
    freq = rng.uniform(*FREQUENCY, size=HARMONICS)
    phase = rng.uniform(0.0, 2 * np.pi, size=HARMONICS)
    weight = rng.uniform(0.2, 1.0, size=HARMONICS)
    centre = rng.uniform(lo, hi)
    reach = rng.uniform(0.0, 1.0) * (hi - lo)
    wave = np.sin(2 * np.pi * freq[:, None] * t[None] + phase[:, None])  # (HARMONICS, T)
    x = (weight[:, None] * wave).sum(axis=0) / weight.sum()  # (T,) within [-1, 1]
    # Clipping holds the limit for a while: the range's ends are reached often, not only
    # at the peak of a rare sample.
    return np.clip(centre + reach * x, lo, hi)


def explore_dofs(t: np.ndarray, table: dict, seed: int, scale: float = 1.0, sync: bool = False,
                 chains: tuple[tuple[str, ...], ...] = ()) -> dict[str, np.ndarray]:
    """DOF trajectories {"joint.dof": (T,) radians} at times t (T,) seconds, a pure function of `seed`, `scale`, `sync`.

    Args:
        t: times (T,), seconds.
        table: the domain's DOF table, "joint.dof" -> (axis, (low, high) radians).
        seed: the motion's seed.
        scale: in [0, 1], every angle multiplied by it (1: the motion as drawn; 0: rest).
        sync: move each of `chains` as one: a chain moves with probability ACTIVE, on one
            wave s(t) in [-1, 1], and each of its DOFs is at s x its range's end on that side
            of rest (s x high for s >= 0, -s x low otherwise). Draws from a stream of its own.
        chains: the table's chains (`dof_chains`); only `sync` uses them.
    """
    if not 0.0 <= scale <= 1.0:
        raise ValueError(f"an exploring motion's scale must be within [0, 1], got {scale}")
    if sync:
        if sorted(d for c in chains for d in c) != sorted(table):
            raise ValueError("a synchronised exploring motion needs chains that hold every DOF of the table once")
        rng = np.random.default_rng([seed, _SYNC_STREAM])
        out = {}
        for chain in chains:
            moves = rng.uniform() < ACTIVE
            s = _wave(rng, t, -1.0, 1.0)
            if moves:
                out.update({d: scale * np.where(s >= 0, s * table[d][1][1], -s * table[d][1][0]) for d in chain})
        return out
    rng = np.random.default_rng(seed)
    out = {}
    for name, (_, (lo, hi)) in table.items():  # the table's fixed order: the same draws every call
        moves = rng.uniform() < ACTIVE
        wave = _wave(rng, t, lo, hi)
        if moves:
            out[name] = scale * wave
    return out


def sample_explore(rng: np.random.Generator, motion: type):
    """An exploring motion of `motion`'s domain (a `motions.Motion` subclass with a `dof_table`)."""
    return motion(EXPLORE, {"seed": int(rng.integers(2**31))})


def dof_ranges(motions_: list, times: np.ndarray) -> dict[str, tuple[float, float]]:
    """{"joint.dof": (min, max) radians} over `motions_` at `times` (T,) seconds; DOFs never moved count as 0."""
    lo: dict[str, float] = {}
    hi: dict[str, float] = {}
    for m in motions_:
        for name, values in m.dofs(times).items():
            values = np.broadcast_to(values, times.shape)
            lo[name] = min(lo.get(name, 0.0), float(values.min()))
            hi[name] = max(hi.get(name, 0.0), float(values.max()))
    return {name: (lo[name], hi[name]) for name in lo}


def coverage_table(domain_name: str = "human", samples: int = 200, seed: int = 0) -> list[dict]:
    """Per DOF: the range of the unseen families, of the seen families, and of training (seen + explore).

    Each of `samples` motions is evaluated over 4 s at 10 fps (the window starts of
    `data_gen.dataset` lie in [0, 4) s). Returns rows {"dof", "unseen", "seen", "train"},
    each a (min, max) in radians (0 where nothing moves that DOF), in the DOF table's order.
    """
    from .domains import domain

    dom = domain(domain_name)
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, 4.5, 0.1)
    draw = lambda families: [dom.sample_motion(rng, families) for _ in range(samples)]  # noqa: E731
    unseen, seen, explore = (dof_ranges(draw(f), times) for f in (dom.unseen, dom.seen, (EXPLORE,)))
    table = draw((EXPLORE,))[0].dof_table
    rows = []
    for name in table:
        s, e = seen.get(name, (0.0, 0.0)), explore.get(name, (0.0, 0.0))
        rows.append({"dof": name, "unseen": unseen.get(name, (0.0, 0.0)), "seen": s,
                     "train": (min(s[0], e[0]), max(s[1], e[1]))})
    return rows


def coverage_markdown(domains=("human", "hand", "quadruped"), samples: int = 200) -> str:
    """data_gen/COVERAGE.md: per domain and DOF, the unseen, seen and training ranges (radians)."""
    fmt = lambda r: f"{r[0]:+.2f} .. {r[1]:+.2f}"  # noqa: E731
    out = ["# Pose coverage of the training distribution",
           "",
           "Written by `data_gen.explore.coverage_markdown()` (a test checks that this file is",
           f"current). Ranges in radians over {samples} motions per column, each evaluated over 4 s:",
           "the unseen families, the seen families, and training (seen families and exploring",
           "motions, `TripletConfig(explore_prob > 0)`). A range 0 .. 0 means no motion of the",
           "column moves that DOF. Training contains every unseen range; the seen families alone",
           "do not (rows marked *).", ""]
    for name in domains:
        out += [f"## {name}", "", "| DOF | unseen | seen | training |", "|---|---|---|---|"]
        for r in coverage_table(name, samples=samples):
            gap = r["seen"][0] > r["unseen"][0] + 1e-9 or r["seen"][1] < r["unseen"][1] - 1e-9
            out.append(f"| {r['dof']}{' *' if gap else ''} | {fmt(r['unseen'])} | {fmt(r['seen'])} | {fmt(r['train'])} |")
        out.append("")
    return "\n".join(out)
