"""The procedural corpus: conversational utterances, eSpeak NG timings and rule-based head motion.

PROCEDURAL DATA. The study's recordings (the Edinburgh Speaker Personality and MoCap Dataset)
cannot be had here, so this module stands in for them. Nothing it makes is a recording of a
person, and results on it are results on procedural data, not on human motion.

Each utterance comes from :mod:`synthesis.corpus.grammar`, is spoken by eSpeak NG in the voice and at the
rate of one of 13 speakers (word timings from eSpeak's word events), and gets 6-DoF head motion at
100 Hz made of

* the speaker's rest posture and a slow drift (an Ornstein-Uhlenbeck process, about 2 s time
  constant, 0.5 to 1.2 degrees), pulled back towards rest in pauses (stronger mean reversion in
  silence);
* speech-related motion that depends on timing only (which the random-word control can learn
  as well as the RNN): a speaking posture (the chin lifts by about 2.5 degrees while speaking
  and settles in pauses; head motion grows with speech activity, Busso et al. 2007), a
  phrase-final lowering (the chin drops by about 2 degrees over the last word before a pause of
  0.3 s or more, or the end; Hadar et al. 1983), a 1-degree pitch pulse at each word onset, and
  band-limited (0.5 to 4 Hz) noise whose amplitude follows the speaking envelope;
* gestures triggered by what is said, after McClave (2000), Heylen (2005) and Busso et al. (2007):

  ========================  ===================================================================
  trigger                   gesture
  ========================  ===================================================================
  affirmation (yeah, yes)   nod: 2 to 3 pitch cycles at about 2.2 Hz, 3 to 6 degrees
  negation (no, not, n't)   shake: 2 to 3 yaw cycles at about 2.6 Hz, 5 to 9 degrees
  inclusive (all, every..)  lateral sweep: one smooth yaw sweep across the word, 6 to 10 degrees
  question                  tilt: roll towards the speaker's side over the last 1.2 s, chin up
  reported speech           turn: yaw away by 8 to 14 degrees while the quote lasts
  emphasis (really + word)  downward beat: a quick pitch-down pulse at the content word
  hesitation (um, uh)       aversion: turn and lift away over the hesitation and 0.3 s after
  list items                small alternating lateral beats, one per item
  ========================  ===================================================================

  Each gesture fires with the speaker's trigger probability (0.75 to 0.95); onsets are jittered
  (Gaussian, 40 to 90 ms by speaker); amplitudes are scaled per speaker (0.7 to 1.4) and
  per gesture (uniform 0.8 to 1.2);
* translations coupled to rotations: the head's centre sits 110 mm above and 15 mm in front of a
  neck pivot, so a rotation moves it by ``R p - p``; plus a slow sway of about 1.5 mm.

All components are smooth (below 6 Hz), so resampling to 25 fps needs no filter; the motion
tests check that. Everything is deterministic from the corpus seed: utterance ``i`` draws from
``np.random.default_rng([seed, i])``, so workers can build utterances in any order.

Sign conventions (match :mod:`renderer`): ``rx`` positive = pitch down (chin towards the chest),
``ry`` positive = the head turns to its own left (the nose moves to the viewer's right), ``rz``
positive = it tilts towards its own right shoulder. These are right-handed rotations about x
(the viewer's right), y (up) and z (out of the face, towards the viewer). Translations in millimetres, y up, z forward.
"""

from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

from synthesis.corpus.grammar import Sentence
from synthesis.motion.maths import euler_to_matrix
from synthesis.words.timing import Word

NATIVE_FPS = 100
N_SPEAKERS = 13
PIVOT_TO_CENTRE_MM = np.array([0.0, 110.0, 15.0])
GENERATOR_VERSION = "procedural/2"  # 2: calibrated to people's spread and speed (issue 24)
PHRASE_PAUSE_S = 0.3  # a silence at least this long ends a phrase

# Rotation columns in the motion array.
RX, RZ, RY = 0, 1, 2


@dataclass(frozen=True)
class SpeakerProfile:
    """One procedural speaker: voice, speaking rate and motion style."""

    id: str
    voice: str
    rate_wpm: int
    pitch: int
    rest_deg: tuple[float, float, float]  # rx, rz, ry rest posture
    amplitude: float  # gesture amplitude scale
    trigger_probability: float  # chance that a triggering word makes its gesture
    jitter_s: float  # sd of gesture onset jitter
    drift_deg: float  # sd of the slow postural drift
    nod_hz: float
    shake_hz: float
    tilt_side: float  # +1 or -1: which way this speaker tilts on questions
    style: str = "extroverted"

    def to_dict(self) -> dict:
        return asdict(self)


# One eSpeak NG voice per speaker, accents cycling; speakers also differ in pitch and rate.
# Only base voices: the "+f2"-style variants add breath noise that eSpeak NG does not draw
# reproducibly, which would make the corpus differ from build to build.
VOICES = (
    "en-us",
    "en-gb-x-rp",
    "en-gb-scotland",
    "en-us-nyc",
    "en-gb-x-gbclan",
    "en-029",
    "en-gb-x-gbcwmd",
    "en-gb",
)


def make_speakers(seed: int, voices: list[str] | None = None) -> list[SpeakerProfile]:
    """The corpus's 13 speakers, drawn from ``seed``; ``voices`` (default :data:`VOICES`) cycle."""
    rng = np.random.default_rng([seed, 10_000])
    voices = list(voices or VOICES)
    speakers = []
    for i in range(N_SPEAKERS):
        speakers.append(
            SpeakerProfile(
                id=f"spk{i + 1:02d}",
                voice=voices[i % len(voices)],
                rate_wpm=int(rng.integers(150, 200)),
                pitch=int(rng.integers(25, 80)),
                rest_deg=tuple(float(v) for v in rng.normal(0.0, [3.0, 2.0, 4.0])),
                amplitude=float(rng.uniform(0.7, 1.4)),
                trigger_probability=float(rng.uniform(0.75, 0.95)),
                jitter_s=float(rng.uniform(0.04, 0.09)),
                drift_deg=float(rng.uniform(0.5, 1.2)),
                nod_hz=float(rng.uniform(1.9, 2.5)),
                shake_hz=float(rng.uniform(2.2, 3.0)),
                tilt_side=float(rng.choice([-1.0, 1.0])),
            )
        )
    return speakers


@dataclass(frozen=True)
class MotionGains:
    """How much each family of rules moves the head: the knobs of the calibration to people.

    ``scripts/calibrate_procedural.py`` prints a grid of these against the corpus's spread and
    speed (:mod:`synthesis.motion.measures`); the defaults are the values it chose
    (docs/procedural-corpus.md, "Calibrated to people").
    """

    sway_deg: float = 5.0  # sd of the slow (0.1 to 0.5 Hz) sway in yaw, times the speaker's scale
    speech: float = 1.25  # scales the timing-only speech motion (posture, pulses, micro-motion)
    gesture: float = 1.5  # scales the gestures the words trigger (nods, shakes, tilts, beats)

    def to_dict(self) -> dict:
        return asdict(self)


GAINS = MotionGains()  # the corpus's gains; MotionGains(0.0, 1.0, 1.0) was procedural/1


# -- gesture shapes -------------------------------------------------------------------------------


def _window(t: np.ndarray, start_s: float, length_s: float) -> np.ndarray:
    """A Hann window over [start_s, start_s + length_s], zero outside."""
    u = (t - start_s) / max(length_s, 1e-3)
    inside = (u >= 0) & (u <= 1)
    return np.where(inside, 0.5 - 0.5 * np.cos(2 * np.pi * np.clip(u, 0, 1)), 0.0)


def _oscillation(t, start_s, cycles, hz):
    """A Hann-windowed sine of ``cycles`` cycles at ``hz`` starting at ``start_s``."""
    length_s = cycles / hz
    return _window(t, start_s, length_s) * np.sin(2 * np.pi * hz * (t - start_s))


def _smooth_box(t, start_s, end_s, ramp_s=0.25):
    """1 between start and end, with raised-cosine ramps of ``ramp_s`` either side."""
    rise = np.clip((t - start_s + ramp_s) / ramp_s, 0, 1)
    fall = np.clip((end_s + ramp_s - t) / ramp_s, 0, 1)
    return (0.5 - 0.5 * np.cos(np.pi * rise)) * (0.5 - 0.5 * np.cos(np.pi * fall))


def _pulse(t, onset_s, down_s=0.12, back_s=0.3):
    """A fast rise to 1 over ``down_s`` and a slower return over ``back_s`` (a beat)."""
    u = t - onset_s
    rise = np.clip(u / down_s, 0, 1)
    fall = np.clip((u - down_s) / back_s, 0, 1)
    return np.where(
        u < 0, 0.0, np.where(u < down_s, np.sin(0.5 * np.pi * rise), np.cos(0.5 * np.pi * fall))
    )


def _bandlimited_noise(rng, n, fps, low_hz, high_hz):
    """Unit-variance noise band-passed to [low_hz, high_hz] (zero-phase)."""
    sos = signal.butter(2, [low_hz, high_hz], btype="band", fs=fps, output="sos")
    pad = int(fps * 2)
    x = signal.sosfiltfilt(sos, rng.standard_normal(n + 2 * pad))[pad:-pad]
    return x / (x.std() + 1e-9)


def _ou(rng, n, fps, tau_s, sd, reversion_scale):
    """Ornstein-Uhlenbeck noise with a per-frame mean-reversion multiplier (zero mean)."""
    dt = 1.0 / fps
    x = np.zeros(n)
    noise = rng.standard_normal(n) * sd * np.sqrt(2 * dt / tau_s)
    for i in range(1, n):
        theta = reversion_scale[i] / tau_s
        x[i] = x[i - 1] - theta * x[i - 1] * dt + noise[i]
    return x


# -- the motion rules -----------------------------------------------------------------------------


def speaking_envelope(words: list[Word], t: np.ndarray) -> np.ndarray:
    """1 while a word is spoken, 0 in silence, with 80 ms raised-cosine edges."""
    envelope = np.zeros_like(t)
    for w in words:
        envelope = np.maximum(envelope, _smooth_box(t, w.start_s, w.end_s, ramp_s=0.08))
    return envelope


def generate_motion(
    sentence: Sentence,
    words: list[Word],
    duration_s: float,
    speaker: SpeakerProfile,
    rng: np.random.Generator,
    fps: int = NATIVE_FPS,
    gains: MotionGains | None = None,
) -> np.ndarray:
    """Head motion (T, 6) float64 at ``fps`` for one spoken sentence.

    ``words`` are the timings of ``sentence.tokens`` (one per token, same order). The gestures
    follow the token tags (see the module docstring); everything else depends on timing only.
    ``gains`` (default :data:`GAINS`) scale the rule families. The result is float64: the corpus
    quantises it before storing it (:func:`synthesis.corpus.store.quantise_motion`), so that it
    is the same on every CPU.
    """
    if len(words) != len(sentence.tokens):
        raise ValueError(f"{len(words)} timed words for {len(sentence.tokens)} tokens")
    gains = GAINS if gains is None else gains
    n = max(1, int(round(duration_s * fps)))
    t = np.arange(n) / fps
    rot = np.zeros((n, 3))
    amp = speaker.amplitude
    speech = gains.speech
    gesture_amp = amp * gains.gesture

    envelope = speaking_envelope(words, t)
    # Slow drift, pulled to rest harder in silence (reversion x1 speaking, x4 silent).
    reversion = 1.0 + 3.0 * (1.0 - envelope)
    for axis, scale in ((RX, 0.8), (RZ, 0.5), (RY, 1.0)):
        rot[:, axis] += _ou(
            rng, n, fps, tau_s=2.0, sd=speaker.drift_deg * scale, reversion_scale=reversion
        )
    # Speech-related micro-motion: timing-only information.
    for axis, scale in ((RX, 0.7), (RZ, 0.3), (RY, 0.5)):
        rot[:, axis] += speech * scale * envelope * _bandlimited_noise(rng, n, fps, 0.5, 4.0)
    posture = np.zeros_like(t)
    for w in words:
        posture = np.maximum(posture, _smooth_box(t, w.start_s, w.end_s, ramp_s=0.3))
        rot[:, RX] += speech * 1.0 * _pulse(t, w.start_s + rng.normal(0, 0.02), 0.1, 0.25)
    rot[:, RX] -= speech * 2.5 * amp * posture
    for w, following in zip(words, [*words[1:], None], strict=True):
        if following is None or following.start_s - w.end_s >= PHRASE_PAUSE_S:
            rot[:, RX] += speech * 2.0 * amp * _smooth_box(t, w.start_s, w.end_s, ramp_s=0.25)
    # The slow sway of a speaking head (0.1 to 0.5 Hz), mostly in yaw, half as large in pauses.
    for axis, scale in ((RX, 0.6), (RZ, 0.4), (RY, 1.0)):
        sway = _bandlimited_noise(rng, n, fps, 0.1, 0.5)
        rot[:, axis] += gains.sway_deg * amp * scale * (0.5 + 0.5 * posture) * sway

    def fires() -> bool:
        return bool(rng.random() < speaker.trigger_probability)

    def onset(s: float) -> float:
        return s + rng.normal(0.0, speaker.jitter_s)

    def gain() -> float:
        return gesture_amp * rng.uniform(0.8, 1.2)

    tokens = sentence.tokens
    for i, (token, w) in enumerate(zip(tokens, words, strict=True)):
        tags = token.tags
        if "affirm" in tags and fires():
            cycles = rng.choice([2, 3])
            rot[:, RX] += 4.5 * gain() * _oscillation(t, onset(w.start_s), cycles, speaker.nod_hz)
        if "negate" in tags and fires():
            cycles = rng.choice([2, 3])
            rot[:, RY] += 7.0 * gain() * _oscillation(t, onset(w.start_s), cycles, speaker.shake_hz)
        if "inclusive" in tags and fires():
            start = onset(w.start_s - 0.1)
            length = (w.end_s - w.start_s) + 0.5
            sweep = np.sin(np.pi * np.clip((t - start) / length, 0, 1) - 0.5 * np.pi)
            rot[:, RY] += 8.0 * gain() * sweep * _window(t, start - 0.15, length + 0.3)
        if "emphasis" in tags and i + 1 < len(tokens) and "emphasis" in tokens[i + 1].tags:
            pass  # the intensifier itself: the beat lands on the content word that follows
        elif "emphasis" in tags and fires():
            rot[:, RX] += 4.0 * gain() * _pulse(t, onset(w.start_s))
        if "hesitation" in tags and fires():
            side = rng.choice([-1.0, 1.0])
            box = _smooth_box(t, onset(w.start_s), w.end_s + 0.3, ramp_s=0.2)
            rot[:, RY] += side * 5.5 * gain() * box
            rot[:, RX] -= 3.0 * gain() * box
        if "list" in tags and fires():
            side = 1.0 if i % 2 else -1.0
            rot[:, RY] += side * 3.0 * gain() * _window(t, onset(w.start_s), 0.45)

    # Reported speech: one turn over the whole quote.
    quote = [w for token, w in zip(tokens, words, strict=True) if "quote" in token.tags]
    if quote and fires():
        side = rng.choice([-1.0, 1.0])
        box = _smooth_box(t, onset(quote[0].start_s), quote[-1].end_s, ramp_s=0.3)
        rot[:, RY] += side * rng.uniform(8.0, 14.0) * gesture_amp * box
        rot[:, RZ] += side * 2.0 * gesture_amp * box
    # Questions: a tilt over the last 1.2 s of speech, held to the end, chin slightly up.
    if sentence.is_question and fires():
        end_of_speech = words[-1].end_s
        rise = np.clip((t - (end_of_speech - 1.2)) / 0.6, 0, 1)
        tilt = 0.5 - 0.5 * np.cos(np.pi * rise)
        rot[:, RZ] += speaker.tilt_side * 6.0 * gain() * tilt
        rot[:, RX] -= 2.0 * gesture_amp * tilt

    rot += np.asarray(speaker.rest_deg)
    motion = np.zeros((n, 6))
    motion[:, :3] = rot
    motion[:, 3:] = _coupled_translations(rot) + np.stack(
        [_ou(rng, n, fps, 3.0, 1.5, np.ones(n)) for _ in range(3)], axis=1
    )
    return motion


def speak_utterance(index: int, seed: int, speaker: SpeakerProfile):
    """Utterance ``index`` of the corpus of ``seed``, spoken by ``speaker`` through eSpeak NG:
    ``(sentence, speech, words, rng)``, where ``rng`` is the utterance's generator, ready to draw
    its motion. The grammar is drawn until eSpeak says the sentence in 2 to 10 s."""
    from synthesis.corpus.grammar import Grammar
    from synthesis.words import tts

    rng = np.random.default_rng([seed, index])
    grammar = Grammar(rng)
    for _attempt in range(50):
        sentence = grammar.utterance()
        speech = tts.speak(
            sentence.text(), voice=speaker.voice, rate_wpm=speaker.rate_wpm, pitch=speaker.pitch
        )
        if 2.0 <= speech.duration_s <= 10.0 and len(speech.words) == len(sentence.tokens):
            break
    else:
        raise RuntimeError(f"utterance {index}: no sentence of 2 to 10 s in 50 draws")
    words = [
        Word(token.word, w.start_s, w.end_s)
        for token, w in zip(sentence.tokens, speech.words, strict=True)
    ]
    return sentence, speech, words, rng


def _coupled_translations(rot_deg: np.ndarray) -> np.ndarray:
    """Translation (mm) of the head's centre when it rotates about the neck pivot: R p - p.

    Axes are x right, y up, z forward; rx is pitch about x with positive chin-down, which moves
    the centre forward and down; ry yaw about y; rz roll about z.
    """
    # Map our sign conventions onto right-handed rotations about x (right), y (up), z (forward).
    angles = np.stack([rot_deg[:, RX], rot_deg[:, RZ], rot_deg[:, RY]], axis=1)
    matrices = euler_to_matrix(angles)
    centre = matrices @ PIVOT_TO_CENTRE_MM
    return centre - PIVOT_TO_CENTRE_MM
