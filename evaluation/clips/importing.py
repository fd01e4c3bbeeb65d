"""An experiment from a manifest (``manage.py import_experiment``): its settings and conditions,
then its clips through the one storing path (:func:`evaluation.clips.store.store_phrases`).

On any error nothing is stored, in the database or in media storage.
"""

from evaluation import actions
from evaluation.clips import store
from evaluation.clips.store import ImportRefused
from evaluation.designs import DEFAULT
from evaluation.models import Experiment
from stimuli.manifest import ManifestSpec


def import_experiment(spec: ManifestSpec, *, open_now: bool, replace: bool) -> Experiment:
    """Create the experiment described by ``spec`` (already checked by ``read_manifest``).

    The stored clips and posters are padded copies, one byte size per phrase and kind. Raises
    ManifestError (:class:`~evaluation.clips.store.ClipsRefused`) for unreadable, mismatched or
    unpaddable files and ImportRefused when the slug exists (without ``replace``) or the existing
    experiment already has responses.
    """
    probes = store.check_phrases(spec.phrases)
    return store.store_phrases(
        lambda: _create(spec, open_now=open_now, replace=replace), spec.phrases, probes
    )


def _create(spec: ManifestSpec, *, open_now: bool, replace: bool) -> Experiment:
    code = None
    existing = Experiment.objects.select_for_update().filter(slug=spec.slug).first()
    if existing is not None:
        if not replace:
            raise ImportRefused(
                f"an experiment with slug {spec.slug!r} exists; pass --replace to replace it"
            )
        if existing.has_responses():
            raise ImportRefused(
                f"experiment {spec.slug!r} already has responses; it cannot be replaced "
                "(close it and import under a new slug)"
            )
        # Keep the participant link of the replaced experiment working.
        code = existing.code
        actions.delete_experiment(existing)
    return actions.create_experiment(
        slug=spec.slug,
        code=code,
        conditions=spec.conditions,
        mismatched_of=spec.mismatched_of,  # a manifest's twins: their clips as made
        status=Experiment.Status.OPEN if open_now else Experiment.Status.DRAFT,
        **spec_settings(spec),
    )


def spec_settings(spec: ManifestSpec) -> dict:
    """A manifest's settings as :func:`evaluation.actions.create_experiment` takes them."""
    return {
        "title": spec.title,
        "design": spec.design or DEFAULT,
        "instructions": spec.instructions,
        "scale": spec.scale,
        "slider_start": spec.slider_start,
        "phrases_per_participant": spec.phrases_per_participant,
        "completion_url": spec.completion_url,
    }
