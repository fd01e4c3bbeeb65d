"""What every clip of an experiment meets, written once: the file kinds and their stored suffixes,
and the length rule (a phrase's clips differ by at most one frame).

Every way in (uploads, ZIPs, manifests, clip tasks, attention checks) and the readiness check
apply these; nothing else spells them out.
"""

from collections.abc import Mapping

# The files a clip has, and the suffix each is stored under: the MP4 is required, a WebM and a
# poster frame are optional.
SUFFIXES = {"mp4": ".mp4", "webm": ".webm", "poster": ".png"}
VIDEO_KINDS = ("mp4", "webm")

# The clips of a phrase (every condition's, MP4 and WebM) may differ by this many frames: an
# encoder may add or drop the last frame, and no rater can tell one frame (40 ms at 25 fps).
FRAME_TOLERANCE = 1


def length_problem(frames: Mapping[str, int]) -> str | None:
    """What is wrong with the lengths of one phrase's clips (``{clip: frames}``, each clip named
    as the caller wants it shown), or None when they differ by at most FRAME_TOLERANCE."""
    if not frames or max(frames.values()) - min(frames.values()) <= FRAME_TOLERANCE:
        return None
    listing = "; ".join(f"{name}: {n} frames" for name, n in frames.items())
    return f"its clips differ in length by more than one frame ({listing})"
