"""Using a trained model: transfer any length, interpolate in latent space, denoise, load the shipped one.

Dimensions: T frames, N1 driving vertices, N2 target vertices, C channels.
"""
from __future__ import annotations

from pathlib import Path

import torch

from lart_mini.meshes.validate import HUMAN_SCALE, InputError, check_faces, check_points, scale_factor
from lart_mini.network.cache import EncodedFrames
from lart_mini.network.losses import centre
from lart_mini.network.model import LART
from .checkpoint import CHECKPOINTS, load_model, shipped
from .drive_correct import drive_corrected
from .driving_turns import remade
from .mirror import mirror_average
from .rigid import RigidRefiner
from .self_correct import self_correct as correct_by_self_transfer
from .twist import TwistGain
from .via_rest import UNPOSE_ALPHA, answer_setting, rest_body, via_rest as blend_via_rest
from .windows import encode_driving, transfer_encoded

PRETRAINED = "lart_small.pt"
#: Target vertices encoded, attended and decoded at a time by `transfer`: 3 frames x 1,024
#: vertices x 259 channels is 3 MB a tensor, near a core's cache. `transfer` of 9 frames on
#: the 2-core Xeon, 2 threads, in ms a frame against one chunk of the whole mesh: 6,890
#: vertices 100 against 110, 28,000 vertices 311 against 611 (chunks of 256 to 2,048 were
#: within 13% of the best).
DECODE_CHUNK = 1024


def pretrained_for(domain: str = "human") -> Path:
    """The shipped checkpoint of a body domain: lart_small.pt for the human, <domain>_small.pt otherwise."""
    return CHECKPOINTS / (PRETRAINED if domain == "human" else f"{domain}_small.pt")


def load_pretrained(name: str = PRETRAINED, device: str | torch.device = "cpu") -> LART:
    """A checkpoint shipped with the package (trained by a committed config), in eval mode.

    `name` is a file in lart_mini/checkpoints, with or without ".pt" ("hand_small" or
    "hand_small.pt"); an unknown name's error lists the shipped ones.
    """
    return load_model(shipped(name), map_location=device)[0]


def _as_batch(x, dims: int, name: str) -> tuple[torch.Tensor, bool]:
    """Validated float32 with a batch axis added when x has `dims` - 1 dimensions."""
    forms = {3: "(N, 3) or (B, N, 3)", 4: "(T, N, 3) or (B, T, N, 3)"}
    x = check_points(x, name, dims=(dims - 1, dims), expected=forms[dims])
    return (x[None], True) if x.dim() == dims - 1 else (x, False)


def _check_window(model: LART, window: int) -> None:
    if not isinstance(window, int) or window < 1:
        raise InputError(f"window must be a positive number of frames, got {window!r}")
    if model.config.temporal_embedding and window > model.config.max_frames:
        raise InputError(f"window must be at most the model's max_frames={model.config.max_frames}, got {window}")


@torch.no_grad()
def transfer(model: LART, driving: torch.Tensor, target: torch.Tensor, window: int = 3,
             overlap: int = 1, frames_per_pass: int = 3, vertex_chunk: int = DECODE_CHUNK,
             scale: tuple[float, float] = HUMAN_SCALE, mirror: bool = False,
             self_correct: bool = False, via_rest: bool = False, rigid: bool = False, target_faces=None,
             rest: torch.Tensor | None = None, rest_driver: LART | None = None, drive_correct: bool = False,
             driving_faces=None, twist: bool = False, driving_rest: torch.Tensor | None = None) -> torch.Tensor:
    """Transfer a driving sequence of any length onto a target, each frame computed once.

    The temporal Transformer sees windows of `window` frames stepping by `window - overlap`;
    where windows overlap, their per-frame pose codes (C numbers a frame) are blended with
    linearly rising / falling weights, so there is no seam. Everything else is done once:
    each driving frame is encoded once (its pooled code and its attention keys and values),
    the target's features, queries and SPAdaIN modulations once, and each output frame is
    attended and decoded once, from its blended code, `vertex_chunk` target vertices at a
    time (`LART.decode_in_chunks`: the norms still see the whole mesh). Inputs are centred
    on their bounding-box centres (the training protocol). Memory is that of
    `frames_per_pass` frames (and of a vertex chunk of `ENCODE_FRAMES` driving frames),
    whatever T: linear in N2.

    Args:
        driving: FloatTensor of shape (T, N1, 3) or (B, T, N1, 3), metres.
        target: FloatTensor of shape (N2, 3) or (B, N2, 3), metres.
        window: frames the temporal model sees at once (at most the model's max_frames).
        overlap: frames shared by consecutive windows, 0 <= overlap < window.
        frames_per_pass: output frames attended and decoded in one call.
        vertex_chunk: target vertices attended and decoded at a time (speed only: the
            result is the same up to float rounding).
        scale: the model's size range; a mesh outside it is taken to be in other units
            and rescaled by a power of ten with a ScaleWarning (lart_mini.meshes.validate).
        mirror: also transfer the mirror images (x -> -x) and average the two answers
            (`lart_mini.pipeline.mirror`): less error for twice the time, for left-right
            symmetric bodies facing +Z with Y up (the human, the quadruped).
        self_correct: also transfer the target onto itself and take part (`ALPHA`; with
            `via_rest`, `via_rest.ANSWER_ALPHA`) of that answer's error off every frame
            (`lart_mini.pipeline.self_correct`): less error for one more window per target.
            With `mirror`, the self-transfer is mirror-averaged too.
        via_rest: for a posed target, first bring it to rest with the model (self-corrected
            at `via_rest.UNPOSE_ALPHA`, refined onto its own patches, `via_rest.ROUNDS` times),
            transfer onto that as well and blend the two answers (`lart_mini.pipeline.via_rest`):
            less error onto posed targets, for about three times the time (two and a half with
            a `rest_driver`); a target at rest is left to the plain path. Needs `target_faces`.
        rigid: refine every output frame towards a surface made of the target's own patches,
            turned (`lart_mini.pipeline.rigid`, as rigid as possible): a smoother skin and
            less error, after the options above. Needs `target_faces`.
        target_faces: int array or LongTensor of shape (F, 3), the target's triangles (for
            `via_rest` and `rigid`).
        rest: FloatTensor of shape (N0, 3), metres: a body at rest of the model's kind, the
            driving sequence `via_rest` brings the target to rest with (default: the
            human template at rest, `via_rest.rest_body()`).
        rest_driver: for `via_rest`, a model trained on targets at rest (the human's:
            `load_pretrained(via_rest.REST_DRIVER)`): it gives both answers, onto the target
            and onto its estimate at rest (self-corrected at `via_rest.REST_DRIVER_ALPHA`
            with `self_correct`), the estimate's share rising to `via_rest.REST_DRIVER_SHARE`;
            `model` still brings the target to rest. Less error (benchmarks/rest_driver.md).
        drive_correct: first transfer the driving sequence onto the driving body itself (its
            first frame, with every option above), and feed the model the sequence plus a
            share `drive_correct.BETA` of that answer's error (`lart_mini.pipeline.drive_correct`):
            the motion exaggerated where the model falls short of it, for one more transfer
            onto the driving body. With `via_rest` or `rigid` it needs `driving_faces`.
        driving_faces: int array or LongTensor of shape (F1, 3), the driving mesh's triangles
            (for `drive_correct` with `via_rest` or `rigid`).
        twist: last, turn every elongated piece of the answer further about its own long axis
            (`lart_mini.pipeline.twist`, gain `twist.GAIN`): the model under-twists limbs, which
            PMD hardly sees and the face normals do. Needs `target_faces`; chosen on top of the
            best setting on the human's seen split, where it betters the normals a little, on
            the unseen families a little worse (benchmarks/twist_gain.md).
        driving_rest: FloatTensor of shape (N1, 3) or (B, N1, 3), metres: the driving body at
            rest, in the driving frames' vertex order and units. Given, the answer (every option
            above) is re-made of the target's own patches at rest, each turned as the driving
            body's counterpart turns from that rest to the frame (`lart_mini.pipeline.driving_turns`):
            the limbs turned the driving body's way. The target at rest is the target itself, or
            with `via_rest` and a posed target its estimate at rest (the share of the driving
            body's turns then `driving_turns.POSED_SHARE`); without `via_rest` the target is
            taken to be at rest. Needs `target_faces`.

    Returns:
        FloatTensor of shape (T, N2, 3) or (B, T, N2, 3) (matching the input), centred
        on the target's bounding-box centre, in the target's units. A sequence of at most
        `window` frames gives exactly `model(driving, target)` (`MirrorAveraged(model)`
        with `mirror`, `SelfCorrected(...)` of it with `self_correct`), blended `via_rest`, `rigid` refined,
        fed the corrected driving sequence with `drive_correct`, turned with `twist`.

    Raises:
        InputError: a malformed, non-finite, empty or zero-extent input (the message
            names the argument).
    """
    driving, single = _as_batch(driving, 4, "driving")
    target, _ = _as_batch(target, 3, "target")
    _check_window(model, window)
    if not 0 <= overlap < window:
        raise InputError(f"overlap must be in [0, window), got overlap={overlap}, window={window}")
    if not isinstance(frames_per_pass, int) or frames_per_pass < 1:
        raise InputError(f"frames_per_pass must be a positive number of frames, got {frames_per_pass!r}")
    if not isinstance(vertex_chunk, int) or vertex_chunk < 1:
        raise InputError(f"vertex_chunk must be a positive number of vertices, got {vertex_chunk!r}")
    if driving.shape[0] != target.shape[0]:
        raise InputError(f"driving and target must have the same batch size, got shapes "
                         f"{tuple(driving.shape)} and {tuple(target.shape)}")
    if rigid or via_rest or twist or driving_rest is not None:  # before the model runs, so a bad mesh costs nothing
        if target_faces is None:
            option = ("rigid refinement" if rigid else "via_rest" if via_rest else "twist" if twist
                      else "driving_rest (the driving body's turns)")
            raise InputError(f"{option} needs the target's triangles: pass target_faces=(F, 3) indices")
        target_faces = check_faces(target_faces, target.shape[1], "target_faces")
    if drive_correct and (rigid or via_rest):  # the driving body is a target too, refined the same way
        if driving_faces is None:
            raise InputError("drive_correct with rigid refinement or via_rest needs the driving mesh's "
                             "triangles: pass driving_faces=(F1, 3) indices")
        driving_faces = check_faces(driving_faces, driving.shape[2], "driving_faces")
    if driving_rest is not None:
        driving_rest, _ = _as_batch(driving_rest, 3, "driving_rest")
        if driving_rest.shape[0] not in (1, driving.shape[0]) or driving_rest.shape[1] != driving.shape[2]:
            raise InputError(f"driving_rest must be the driving body at rest, ({driving.shape[2]}, 3) or "
                             f"({driving.shape[0]}, {driving.shape[2]}, 3), got {tuple(driving_rest.shape)}")
    if rest_driver is not None and not via_rest:
        raise InputError("rest_driver answers onto the target brought to rest: pass via_rest=True with it")
    if via_rest:
        rest = rest_body() if rest is None else check_points(rest, "rest")
        rest = rest * scale_factor(rest, "rest", scale)
    d_scale, t_scale = scale_factor(driving, "driving", scale), scale_factor(target, "target", scale)
    # in the model's float type: a float64 model (the equivalence tests) computes in float64
    weights = next(model.parameters())
    device, dtype = weights.device, weights.dtype
    driving, target = centre(driving.to(device, dtype) * d_scale), centre(target.to(device, dtype) * t_scale)
    model.check_inputs(driving[:, :window], target, 0)  # one window's worth (all T when T < window)

    # Each driving sequence's frames encoded once, whatever the targets it drives: via_rest
    # transfers the same sequence onto the target and onto its estimate at rest. Keyed by the
    # tensor itself (kept alive here, so its id is not reused).
    encoded: dict[tuple[int, int], tuple[torch.Tensor, EncodedFrames]] = {}

    def answer_of(net):  # net's transfer, or its mirror average with `mirror`
        def run(driving, target):
            key = id(net), id(driving)
            if key not in encoded:
                encoded[key] = (driving, encode_driving(net, driving, frames_per_pass, vertex_chunk))
            return transfer_encoded(net, encoded[key][1], target, window, overlap, frames_per_pass, vertex_chunk)
        return (lambda driving, target: mirror_average(run, driving, target)) if mirror else run

    answer = answer_of(model)
    frames = min(window, driving.shape[1])  # the self-transfer's and the unposing's window

    def corrected(alpha, run=answer):  # run with a share alpha of its self-transfer error taken off
        return lambda driving, target: correct_by_self_transfer(run, driving, target, alpha=alpha, frames=frames)

    # the target's own work (a factorisation, the rounds' map) once per target
    refiners = [RigidRefiner(t, target_faces) for t in target] if rigid or via_rest else None
    alpha, top = answer_setting(self_correct, via_rest, rest_driver is not None)
    final = corrected(alpha, answer if rest_driver is None else answer_of(rest_driver))  # alpha 0: the answer itself

    def whole(driving, target, refiners, keep=None):  # the answer with every option, centred, in metres
        out = (blend_via_rest(final, driving, target, refiners, centre(rest.to(device, dtype)),
                              unpose=corrected(UNPOSE_ALPHA), top=top, frames=frames, keep=keep)
               if via_rest else final(driving, target))
        return torch.stack([refine(o) for refine, o in zip(refiners, out)]) if rigid else out

    given = driving  # the driving frames as they are: the turns are theirs, not the corrected ones
    if drive_correct:  # the driving body is a target too, refined the same way
        driving = drive_corrected(whole, driving, [driving_faces] * len(driving) if rigid or via_rest else None)
    kept: dict = {}  # the target's estimate at rest, from via_rest
    out = whole(driving, target, refiners, kept)
    if driving_rest is not None:
        d_rest = centre(driving_rest.to(device, dtype) * d_scale).expand(len(target), -1, -1)
        out = torch.stack([remade(o, d, t, r, target_faces, kept, b, None if refiners is None else refiners[b])
                           for b, (o, d, t, r) in enumerate(zip(out, given, target, d_rest))])
    if twist:  # on the answer alone: the driving body's self-transfer above is not turned
        out = torch.stack([TwistGain(t, target_faces)(o) for t, o in zip(target, out)])
    out = out / t_scale  # back in the target's own units
    return out[0] if single else out


@torch.no_grad()
def interpolate(model: LART, start: torch.Tensor, end: torch.Tensor, target: torch.Tensor,
                steps: int = 8, scale: tuple[float, float] = HUMAN_SCALE) -> torch.Tensor:
    """In-between frames by latent interpolation (paper sec. 3.3): decode (1 - a) Z^1 + a Z^T.

    Args:
        start, end: FloatTensor of shape (N1, 3), the first and last driving frames, metres.
        target: FloatTensor of shape (N2, 3), metres.
        steps: number of output frames, alpha = 0 ... 1 inclusive.
        scale: see `transfer`.

    Returns:
        FloatTensor of shape (steps, N2, 3), centred, in the target's units.
    """
    start, end = check_points(start, "start"), check_points(end, "end")
    target = check_points(target, "target")
    if start.shape != end.shape:
        raise InputError(f"start and end must be frames of one mesh (same vertices), got shapes "
                         f"{tuple(start.shape)} and {tuple(end.shape)}")
    if not isinstance(steps, int) or steps < 2:
        raise InputError(f"steps must be an integer >= 2 (both end frames are included), got {steps!r}")
    pair = torch.stack([start, end])                                  # (2, N1, 3)
    d_scale, t_scale = scale_factor(pair, "start/end", scale), scale_factor(target, "target", scale)
    weights = next(model.parameters())
    device, dtype = weights.device, weights.dtype
    driving = centre(pair[None].to(device, dtype) * d_scale)          # (1, 2, N1, 3)
    target = centre(target[None].to(device, dtype) * t_scale)         # (1, N2, 3)
    model.check_inputs(driving, target, 0)
    # The cached, chunked path of `transfer`: the two frames encoded once, the target once,
    # and the blended latents decoded `DECODE_CHUNK` vertices at a time (memory linear in N2)
    frames = model.encode_frames(driving, DECODE_CHUNK)
    prepared = model.prepare_target(target, chunk=DECODE_CHUNK)
    alpha = torch.linspace(0, 1, steps, device=device, dtype=dtype)
    out = model.decode_in_chunks(frames, prepared, model.window_codes(frames), DECODE_CHUNK, blend=alpha)
    return out[0] / t_scale                                           # (steps, N2, 3)


@torch.no_grad()
def denoise(model: LART, noisy: torch.Tensor, template: torch.Tensor, window: int = 3,
            scale: tuple[float, float] = HUMAN_SCALE, mirror: bool = False,
            self_correct: bool = False, via_rest: bool = False, rigid: bool = False, template_faces=None,
            rest: torch.Tensor | None = None, rest_driver: LART | None = None) -> torch.Tensor:
    """Clean a noisy sequence by transferring its motion onto a clean mesh of the same body.

    The model only reads the driving meshes through order-invariant pooled and attended
    features, so small per-vertex noise barely changes what it decodes onto the clean
    `template` (paper sec. 4.5).

    Args:
        noisy: FloatTensor of shape (T, N1, 3), metres.
        template: FloatTensor of shape (N2, 3), a clean mesh of the subject, metres.
        mirror: average with the mirror images' answer, as `transfer` does.
        self_correct: take off part of the self-transfer's error, as `transfer` does.
        via_rest, rest, rest_driver: bring a posed template to rest first, as `transfer` does.
        rigid, template_faces: refine towards the template's own surface, as `transfer` does
            (`target_faces`; `via_rest` needs them too).

    Returns:
        FloatTensor of shape (T, N2, 3), metres.
    """
    noisy = check_points(noisy, "noisy", dims=(3,))
    template = check_points(template, "template")
    return transfer(model, noisy, template, window=window, scale=scale, mirror=mirror, self_correct=self_correct,
                    via_rest=via_rest, rigid=rigid, target_faces=template_faces, rest=rest, rest_driver=rest_driver)
