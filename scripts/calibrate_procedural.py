"""Calibrate the procedural corpus's motion to people: a grid of gains -> spread and speed.

PROCEDURAL DATA. For each combination of the rule families' gains
(:class:`synthesis.corpus.procedural.MotionGains`) it makes the motion of the corpus's first
``--n`` utterances (the build's sentences, speakers and timings; eSpeak NG runs once per
utterance, in this process) and measures it as ``corpus info`` does
(:mod:`synthesis.motion.measures`). Two public recorded speakers measure 7.9 deg / 21.5 deg/s and
12.5 deg / 29.0 deg/s; ``procedural.GAINS`` holds the row the corpus uses.

    python -m scripts.calibrate_procedural --n 200
    python -m scripts.calibrate_procedural --n 200 --sway 0 4 6 --speech 1 1.5 --gesture 1 1.6
"""

import argparse
import copy
import itertools
import sys
from dataclasses import replace

from synthesis.corpus import procedural
from synthesis.motion.maths import Motion
from synthesis.motion.measures import measure

TARGET_SPREAD_DEG = (7.0, 13.0)
TARGET_SPEED_DEG_PER_S = (20.0, 30.0)


def spoken_utterances(n: int, seed: int = 0) -> list[tuple]:
    """The first ``n`` utterances of the corpus of ``seed``: (sentence, words, duration_s,
    speaker, rng), with ``rng`` ready to draw the motion (copy it before each use)."""
    speakers = procedural.make_speakers(seed)
    spoken = []
    for index in range(n):
        speaker = speakers[index % len(speakers)]
        sentence, speech, words, rng = procedural.speak_utterance(index, seed, speaker)
        spoken.append((sentence, words, speech.duration_s, speaker, rng))
    return spoken


def measure_gains(spoken: list[tuple], gains: procedural.MotionGains) -> dict:
    """Spread and speed of the motion ``gains`` give the ``spoken`` utterances."""
    motions = (
        Motion(
            procedural.generate_motion(
                sentence, words, duration_s, speaker, copy.deepcopy(rng), gains=gains
            ),
            procedural.NATIVE_FPS,
        )
        for sentence, words, duration_s, speaker, rng in spoken
    )
    figures = measure(motions)
    return {"spread_deg": figures.spread_deg, "speed_deg_per_s": figures.speed_deg_per_s}


def in_target(figures: dict) -> bool:
    low, high = TARGET_SPREAD_DEG
    slow, fast = TARGET_SPEED_DEG_PER_S
    return low <= figures["spread_deg"] <= high and slow <= figures["speed_deg_per_s"] <= fast


def grid(spoken: list[tuple], sways, speeches, gestures):
    """``(gains, figures)`` for every combination, in order."""
    for sway, speech, gesture in itertools.product(sways, speeches, gestures):
        gains = replace(procedural.GAINS, sway_deg=sway, speech=speech, gesture=gesture)
        yield gains, measure_gains(spoken, gains)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m scripts.calibrate_procedural", description=__doc__
    )
    parser.add_argument("--n", type=int, default=200, help="utterances (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="corpus seed (default %(default)s)")
    default = procedural.GAINS
    parser.add_argument(
        "--sway", type=float, nargs="+", default=[0.0, default.sway_deg], help="sway sd, degrees"
    )
    parser.add_argument(
        "--speech", type=float, nargs="+", default=[1.0, default.speech], help="speech gains"
    )
    parser.add_argument(
        "--gesture", type=float, nargs="+", default=[1.0, default.gesture], help="gesture gains"
    )
    args = parser.parse_args(argv)
    if args.n < 1:
        parser.error("--n must be at least 1")
    print(
        f"PROCEDURAL DATA: the first {args.n} utterances of the corpus of seed {args.seed}; "
        f"people: spread {TARGET_SPREAD_DEG[0]:g}-{TARGET_SPREAD_DEG[1]:g} deg, "
        f"speed {TARGET_SPEED_DEG_PER_S[0]:g}-{TARGET_SPEED_DEG_PER_S[1]:g} deg/s"
    )
    print(f"{'sway_deg':>8} {'speech':>6} {'gesture':>7} {'spread':>7} {'speed':>6}")
    spoken = spoken_utterances(args.n, args.seed)
    sways, speeches, gestures = (sorted(set(v)) for v in (args.sway, args.speech, args.gesture))
    for gains, figures in grid(spoken, sways, speeches, gestures):
        mark = "  in range" if in_target(figures) else ""
        chosen = "  (procedural.GAINS)" if gains == procedural.GAINS else ""
        print(
            f"{gains.sway_deg:8.2f} {gains.speech:6.2f} {gains.gesture:7.2f} "
            f"{figures['spread_deg']:7.2f} {figures['speed_deg_per_s']:6.2f}{mark}{chosen}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
