"""Building experiments for the survey tests: manifests on disk, or rows straight in the database."""

import json
from datetime import timedelta
from pathlib import Path

from PIL import Image

from django.core.files import File
from django.core.files.storage import default_storage
from django.utils import timezone

from evaluation import actions
from evaluation.models import (
    AttentionCheck,
    ClipEvent,
    Condition,
    Experiment,
    PageView,
    Phrase,
    SliderValue,
    Stimulus,
)
from tests.evaluation.media import make_clip

# The study's four conditions (chapter 5).
CONDITIONS = [
    ("ground_truth", "reference"),
    ("rnn", "system"),
    ("random_rnn", "system"),
    ("encoder_decoder", "system"),
]


def manifest_data(clips: dict[str, Path], phrase_count: int = 3, **overrides) -> dict:
    """A valid manifest (as a dict) whose stimuli point at the generated ``clips``."""
    data = {
        "slug": "head-motion-test",
        "title": "Head Motion Survey",
        "instructions": "Rate how natural the head motion looks.",
        "score_bands": "study",
        "slider_start": 50,
        "phrases_per_participant": phrase_count,
        "completion_url": "https://app.prolific.com/submissions/complete?cc={code}",
        "conditions": [{"name": name, "role": role} for name, role in CONDITIONS],
        "phrases": [
            {
                "key": f"utt-{i:04d}",
                "text": f"phrase number {i}",
                "timings": [["phrase", 0.1, 0.4], ["number", 0.45, 0.8]],
                "audio": str(clips["wav"]),
                "stimuli": {
                    name: {"mp4": str(clips["mp4"]), "webm": str(clips["webm"]),
                           "poster": str(clips["poster"])}
                    for name, _ in CONDITIONS
                },
            }
            for i in range(phrase_count)
        ],
    }  # fmt: skip
    data.update(overrides)
    return data


def uneven_media(folder: Path) -> dict[str, dict[str, str]]:
    """Per condition an mp4, a webm and a poster, as ``{condition: {kind: path}}``; sizes differ.

    The encoder-decoder's clips last 1 s, the others' 1.04 s (25 and 26 frames, within the
    one-frame tolerance), so its clips are the smallest, as in the study; posters of four sizes.
    """
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    for i, (name, _) in enumerate(CONDITIONS):
        duration_s = 1.0 if name == "encoder_decoder" else 1.04
        files[name] = {
            "mp4": str(make_clip(folder / f"{name}.mp4", duration_s)),
            "webm": str(make_clip(folder / f"{name}.webm", duration_s)),
            "poster": str(folder / f"{name}.png"),
        }
        Image.effect_noise((40 + 8 * i, 40 + 8 * i), 50).convert("RGB").save(files[name]["poster"])
    return files


def uneven_manifest_data(clips: dict[str, Path], uneven: dict, phrase_count: int = 2) -> dict:
    """``manifest_data`` whose every phrase shows the ``uneven_media`` files."""
    data = manifest_data(clips, phrase_count=phrase_count)
    for phrase in data["phrases"]:
        phrase["stimuli"] = {name: dict(files) for name, files in uneven.items()}
    return data


def write_manifest(folder: Path, data: dict) -> Path:
    path = folder / "manifest.json"
    path.write_text(json.dumps(data, indent=2))
    return path


def build_experiment(
    clips: dict[str, Path],
    phrase_count: int = 3,
    status: str = Experiment.Status.OPEN,
    first_pk: int | None = None,
    attention_scores=(),
    **fields,
) -> Experiment:
    """An experiment with the study's conditions, saved straight to the database and storage,
    and an attention check (:func:`add_attention_check`) per score in ``attention_scores``.

    ``first_pk`` gives conditions, phrases and stimuli explicit, distinctive primary keys
    (conditions from ``first_pk``, phrases from ``first_pk + 100``, stimuli from ``+ 200``) so a
    test can look for them in what the browser received.
    """
    experiment = Experiment.objects.create(
        slug=fields.pop("slug", "head-motion-test"),
        title=fields.pop("title", "Head Motion Survey"),
        instructions="Rate how natural the head motion looks.",
        phrases_per_participant=phrase_count,
        status=status,
        **fields,
    )

    def pk(offset, i):
        return None if first_pk is None else first_pk + offset + i

    conditions = [
        Condition.objects.create(pk=pk(0, i), experiment=experiment, name=name, role=role)
        for i, (name, role) in enumerate(CONDITIONS)
    ]
    for i in range(phrase_count):
        phrase = Phrase.objects.create(
            pk=pk(100, i), experiment=experiment, key=f"utt-{i:04d}", text=f"phrase number {i}"
        )
        for j, condition in enumerate(conditions):
            stored_stimulus(clips, phrase, condition, pk=pk(200, i * len(conditions) + j))
    for score in attention_scores:
        add_attention_check(experiment, clips, score)
    return experiment


def add_mismatched_twins(experiment, clips) -> list[Condition]:
    """A speech-appropriateness twin ``<name>_mismatched`` of each of ``experiment``'s
    conditions, with a stimulus on every phrase whose files are the generated clips (the
    clip tasks make real ones: evaluation.clips.mismatches)."""
    twins = []
    for condition in list(experiment.shown_conditions()):
        twin = Condition.objects.create(
            experiment=experiment, name=f"{condition.name}_mismatched", role=condition.role,
            matched=condition, mismatch=Condition.Mismatch.MOTION,
        )  # fmt: skip
        twins.append(twin)
        for phrase in experiment.phrases.all():
            stored_stimulus(clips, phrase, twin)
    return twins


def stored_stimulus(clips, phrase, condition, pk=None) -> Stimulus:
    """A 1-s stimulus of ``phrase`` and ``condition`` whose files are the generated clips."""
    stimulus = Stimulus(pk=pk, phrase=phrase, condition=condition, duration_s=1.0, frame_count=25)
    for kind, key in (("mp4", "mp4"), ("webm", "webm"), ("poster", "poster")):
        with open(clips[key], "rb") as handle:
            suffix = Path(clips[key]).suffix
            name = default_storage.save(f"stimuli/{stimulus.token}{suffix}", File(handle))
        getattr(stimulus, kind).name = name
    stimulus.save()
    return stimulus


def add_attention_check(experiment, clips, instructed_score=20, mp4="mp4") -> AttentionCheck:
    """An attention check of ``experiment`` asking for ``instructed_score``, whose files are the
    generated clips (``mp4``: the key of the clip to use), stored like a stimulus's."""
    check = AttentionCheck(experiment=experiment, instructed_score=instructed_score, frame_count=25)
    check.duration_s = 1.4 if mp4 == "long_mp4" else 1.0
    for kind, key in (("mp4", mp4), ("webm", "webm"), ("poster", "poster")):
        if kind == "webm" and mp4 != "mp4":
            continue  # a webm of another length would not be the same clip
        with open(clips[key], "rb") as handle:
            suffix = Path(clips[key]).suffix
            name = default_storage.save(f"stimuli/{check.token}{suffix}", File(handle))
        getattr(check, kind).name = name
    check.save()
    return check


def ratings_post(letters, scores=None) -> dict:
    """POST data for one phrase page: ``score_X`` for each letter (default 50, 51, ...)."""
    scores = scores or [50 + i for i in range(len(letters))]
    return {f"score_{letter}": score for letter, score in zip(letters, scores, strict=True)}


# Each recorded play lasts its clip's duration and this much more (a page is never that exact).
PLAY_SLACK_S = 0.2


def honest_reports(participant, position=1, scores=None, start_ms=1.7e12) -> list[tuple]:
    """The reports an honest page sends, in its order, as ``(letter, fields)`` pairs: per clip in
    turn a play's start, its end the clip's length (and ``PLAY_SLACK_S``) later by the browser's
    clock, and the slider's value (default 50, 51, ...)."""
    clips = participant.clips_at(position)
    values = ratings_post([x for x, _ in clips], scores)
    reports, seq, now_ms = [], 0, start_ms
    for letter, clip in clips:
        end_ms = now_ms + (clip.duration_s + PLAY_SLACK_S) * 1000
        for fields in (
            {"event": "start", "play": 1, "client_ms": now_ms},
            {"event": "end", "play": 1, "client_ms": end_ms, "covered_s": clip.duration_s},
            {"event": "slider", "value": values[f"score_{letter}"]},
        ):
            seq += 1
            reports.append((letter, fields | {"seq": seq}))
        now_ms = end_ms + 500
    return reports


def post_report(client, participant, letter, fields, position=1):
    """One report of the page's script, as it posts it."""
    return client.post(f"/p/{participant.code}/page/{position}/clips/{letter}/", fields)


def watch_and_rate(participant, position=1, scores=None, plays=1, shown_s_ago=120.0) -> dict:
    """Record on the server, at honest times in the past, that page ``position`` was first
    shown ``shown_s_ago`` seconds ago, every clip played ``plays`` times to its end one after
    another, and every slider set to ``scores``; returns the page's POST data."""
    now = timezone.now()
    view, _ = PageView.objects.update_or_create(
        participant=participant, position=position,
        defaults={"first_shown_at": now - timedelta(seconds=shown_s_ago)},
    )  # fmt: skip
    clips = participant.clips_at(position)
    letters = [letter for letter, _ in clips]
    post = ratings_post(letters, scores)
    moment = view.first_shown_at + timedelta(seconds=1)
    seq = 0
    for letter, clip in clips:
        names = clip.event_fields()  # a stimulus or an attention check
        for play in range(1, plays + 1):
            for kind, step_s in (("start", 0.0), ("end", clip.duration_s + PLAY_SLACK_S)):
                moment += timedelta(seconds=step_s)
                seq += 1
                ClipEvent.objects.create(
                    page_view=view, play=play, kind=kind, at=moment, seq=seq,
                    client_ms=moment.timestamp() * 1000,
                    covered_s=clip.duration_s if kind == "end" else None, **names,
                )  # fmt: skip
        seq += 1
        SliderValue.objects.update_or_create(
            page_view=view, **names, defaults={"value": post[f"score_{letter}"], "seq": seq}
        )
    assert moment < now, "the plays do not fit in shown_s_ago"
    return post


# Condition means for participants who finish through the survey (results tests).
FINISHING_MEANS = {"ground_truth": 70, "rnn": 55, "random_rnn": 45, "encoder_decoder": 35}


def finish_participants(
    client, experiment, n, seed=0, low_reference=0, ids=None, pages=None
) -> list:
    """``n`` participants of ``experiment`` who take every page (or the first ``pages``, and are
    then still taking the survey) through the survey's own submit view, scoring each clip
    ``FINISHING_MEANS[condition]`` plus seeded noise (SD 10); the first ``low_reference`` score
    the ground truth 45 points lower. ``ids(i)`` gives participant i's Prolific ids (default
    ``PID<i>``, ``STUDY``, ``S<i>``)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    ids = ids or (lambda i: {"prolific_pid": f"PID{i}", "study_id": "STUDY", "session_id": f"S{i}"})
    people = []
    for i in range(n):
        person = actions.enrol(experiment, ids(i), "pytest", seed=int(rng.integers(2**62)))
        person.instructions_read_at = timezone.now()
        person.save()
        for position in range(1, (pages or person.page_count) + 1):
            scores = []
            for _, stimulus in person.clips_at(position):
                if not isinstance(stimulus, Stimulus):  # an attention check
                    scores.append(stimulus.instructed_score)  # an attentive participant
                    continue
                name = stimulus.condition.name
                drop = 45 if i < low_reference and name == "ground_truth" else 0
                scores.append(
                    int(np.clip(round(FINISHING_MEANS[name] - drop + rng.normal(0, 10)), 0, 100))
                )
            post = watch_and_rate(person, position, scores)
            response = client.post(f"/p/{person.code}/page/{position}/", post)
            assert response.status_code == 302, response.content
        person.refresh_from_db()
        assert person.is_complete == (pages is None)
        people.append(person)
    return people
