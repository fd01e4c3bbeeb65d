"""One function per state change (after zulip's ``zerver/actions/``): the survey's views, the
management commands, the simulator, the demo and the tests all change these things through the
functions here, each doing the whole change (rows and files), so that a rule added to one holds
everywhere.

- :func:`enrol`: a new participant with their pages drawn;
- :func:`store_answer`: a page's answer, stored as the experiment's design stores it;
- :func:`create_experiment`: an experiment and its conditions from a spec's settings;
- :func:`delete_experiment`: an experiment with every file it owns in media storage.
"""

from django.core.files.storage import default_storage
from django.db import transaction
from django.utils import timezone

from evaluation.models import (
    Condition,
    Experiment,
    ExperimentHead,
    Participant,
    Phrase,
    ordering,
    viewing,
)

# The settings an experiment is made from, as a manifest or a study definition names them.
SETTINGS = (
    "title", "design", "instructions", "scale", "slider_start", "phrases_per_participant",
    "completion_url", "captions", "owner", "status",
)  # fmt: skip


def enrol(
    experiment: Experiment,
    external_ids: dict,
    user_agent: str,
    browser_key: str = "",
    seed: int | None = None,
    **fields,
) -> Participant:
    """A new participant of ``experiment`` with a phrase order drawn for them, each page's clips
    and the pages on which they meet the experiment's attention checks, as the experiment's
    design draws them (:meth:`evaluation.designs.base.Design.enrolment_pages`).

    ``seed`` draws the orders (a new random one by default; simulated participants pass
    theirs), ``fields`` are stored as given (``simulated``, ``consented_at``).

    The phrases are drawn among those that have a clip of every condition the pages show
    (``Phrase.objects.ready_for``): a phrase whose clips are still being made reaches only
    participants who enrol after its last clip is stored.

    Raises IntegrityError when this browser or this Prolific id is already enrolled, and
    ValueError when no phrase has all its clips yet or the design needs a clip the
    experiment lacks.
    """
    seed = ordering.new_seed() if seed is None else seed
    phrase_ids = list(Phrase.objects.ready_for(experiment).values_list("pk", flat=True))
    if not phrase_ids:
        raise ValueError(f"no phrase has a clip of every condition yet ({_lacking(experiment)})")
    count = min(experiment.phrases_per_participant, len(phrase_ids))
    order = ordering.phrase_order(seed, phrase_ids, count)
    check_ids = list(experiment.attention_checks.values_list("pk", flat=True))
    pages = experiment.design_kind.enrolment_pages(experiment, order, seed, check_ids)
    return Participant.objects.create(
        experiment=experiment,
        consented_at=fields.pop("consented_at", timezone.now()),
        order_seed=seed,
        user_agent=user_agent[:500],
        browser_key=browser_key,
        **pages,
        **external_ids,
        **fields,
    )


def _lacking(experiment: Experiment) -> str:
    """What the first of ``experiment``'s phrases lacks, by the phrase's key and the condition's
    name (never an id): what a pilot of a draft that cannot enrol is told."""
    needed = list(experiment.page_conditions())
    if not needed:
        return "it has no conditions"
    phrase = experiment.phrases.order_by("key").first()
    if phrase is None:
        return "it has no phrases"
    have = set(phrase.stimuli.values_list("condition_id", flat=True))
    missing = ", ".join(repr(c.name) for c in needed if c.pk not in have)
    return f"phrase {phrase.key!r} has no clip of condition {missing}"


def store_answer(
    participant: Participant,
    position: int,
    clips: list,
    page: viewing.Page,
    answer,
    submitted_at=None,
) -> None:
    """Store page ``position``'s ``answer`` (what the design's answer form gives: MUSHRA's and
    single-stimulus pages ``{letter: score}``, a pair page an int) with what the server recorded
    of its ``clips`` (``(letter, clip)`` pairs) in ``page``: plays and seconds played per clip,
    time on the page; then count the page (the last one completes the survey).

    One transaction; raises IntegrityError when the page was stored meanwhile (a concurrent
    second submit)."""
    with transaction.atomic():
        design = participant.experiment.design_kind
        design.store(participant, position, clips, page, answer, submitted_at)
        participant.record_page(at=submitted_at)


def create_experiment(
    *,
    slug: str,
    conditions: list[tuple[str, str]],
    mismatched_of: dict[str, str] | None = None,
    mismatch: str = Condition.Mismatch.MOTION,
    code: str | None = None,
    **settings,
) -> Experiment:
    """An experiment ``slug`` with ``settings`` (any of :data:`SETTINGS`; the rest take the
    model's defaults) and its ``conditions`` (``(name, role)`` in order); ``mismatched_of``
    ``{twin: the condition it is the mismatched version of}`` makes speech-appropriateness twins
    of kind ``mismatch``. ``code`` keeps the participant link of an experiment it replaces.
    Raises ValueError for a setting it does not know."""
    unknown = sorted(set(settings) - set(SETTINGS))
    if unknown:
        raise ValueError(f"an experiment has no setting {', '.join(unknown)}")
    experiment = Experiment.objects.create(slug=slug, code=code or ordering.new_token(), **settings)
    created = {
        name: Condition.objects.create(experiment=experiment, name=name, role=role)
        for name, role in conditions
    }
    for twin, matched in (mismatched_of or {}).items():
        created[twin].matched = created[matched]
        created[twin].mismatch = mismatch
        created[twin].save(update_fields=["matched", "mismatch"])
    return experiment


def settings_of(experiment: Experiment) -> dict:
    """``experiment``'s settings as :func:`create_experiment` takes them (a copy's, an example
    manifest's), less its owner and status."""
    return {name: getattr(experiment, name) for name in SETTINGS if name not in ("owner", "status")}


def owned_files(experiment: Experiment) -> list[str]:
    """Storage names of every file ``experiment`` owns: its phrases' audio and outside
    mismatch sources, its stimuli, attention checks and their per-phrase clips
    (:meth:`Experiment.media_names`), its clip jobs' motion and staged renders, its head mesh."""
    names = experiment.media_names()
    for job in experiment.clip_jobs.all():
        names += [*job.staged.values(), *([job.motion.name] if job.motion else [])]
    head = ExperimentHead.objects.filter(experiment=experiment).first()
    if head is not None and head.mesh:
        names.append(head.mesh.name)
    return [name for name in names if name]


def delete_experiment(experiment: Experiment) -> int:
    """Delete ``experiment``, its rows, and every file it owns (:func:`owned_files`) once the
    deletion commits (inside a caller's transaction, at its commit; a rollback keeps both).
    Returns how many files were named for deletion."""
    names = owned_files(experiment)
    with transaction.atomic():
        experiment.delete()
        transaction.on_commit(lambda: [default_storage.delete(name) for name in names])
    return len(names)
