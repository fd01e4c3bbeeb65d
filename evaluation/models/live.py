"""Changing a live study: which stored clips no change may touch (docs/running-a-study.md,
"Changing a live study").

Once anyone has answered, every phrase a participant has drawn is **fixed**: its clips are
neither stored anew, nor added to, nor padded again, and its text, timings and audio stay, so
that nothing a participant has drawn changes under them. Everything else may still change: a new
phrase gets its clips (and reaches only participants who enrol once all of them are stored:
``Phrase.objects.ready_for``), a new attention check gets a padded copy on every phrase whose
files need not grow for it.

:func:`refusal` is the rule. Every path that stores clips goes through
:func:`evaluation.clips.store.store_phrases` or :func:`~evaluation.clips.store.store_attention_check`,
which ask it; the upload page and the motion-file form ask it too, to say so before anything is
checked or rendered, and a clip task whose phrase is fixed offers no Retry.
"""

from collections.abc import Iterable
from itertools import chain

from evaluation.models.experiments import Experiment, Phrase

# What the researcher can do instead, said with every refusal.
INSTEAD = "give the new clips to a new phrase (a new key), or make a new experiment"


def fixed_phrase_ids(experiment: Experiment) -> set[int]:
    """Primary keys of ``experiment``'s fixed phrases: none until anyone has answered; then every
    phrase in any participant's drawn pages (answered or still to come)."""
    if experiment.pk is None or not experiment.has_responses():
        return set()
    orders = experiment.participants.values_list("phrase_order", flat=True)
    return set(chain.from_iterable(orders))


def refusal(experiment: Experiment, keys: Iterable[str], what: str = "clips") -> str | None:
    """Why the stored ``what`` of ``experiment``'s phrases ``keys`` cannot change now, or None
    when they can (a key the experiment lacks is a new phrase: always allowed)."""
    fixed = fixed_phrase_ids(experiment)
    if not fixed:
        return None
    keys = sorted(
        Phrase.objects.filter(experiment=experiment, key__in=set(keys), pk__in=fixed).values_list(
            "key", flat=True
        )
    )
    if not keys:
        return None
    listing = ", ".join(repr(k) for k in keys)
    return (
        f"phrase(s) {listing} of {experiment.slug!r} are in the pages of participants, and "
        f"someone has answered: their {what} cannot change (no clip is replaced, added or padded "
        f"again); {INSTEAD}"
    )


def phrase_is_fixed(phrase: Phrase) -> bool:
    """Whether ``phrase``'s stored clips may no longer change (:func:`fixed_phrase_ids`)."""
    return phrase.pk in fixed_phrase_ids(phrase.experiment)


def growth_refusal(experiment: Experiment, key: str, what: str) -> str:
    """Why ``what`` (a new clip of fixed phrase ``key``) cannot be stored: the phrase's files
    would have to grow to keep one byte size per page."""
    return (
        f"{what} is larger than the clips of phrase {key!r} of {experiment.slug!r}, which "
        "participants have in their pages and someone has answered: those files cannot grow "
        "to match it (make the clip no longer than the phrase's clips, or make a new experiment)"
    )
