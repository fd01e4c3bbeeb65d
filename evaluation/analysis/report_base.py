"""What every design's report shares (each report module fills it in: :mod:`.mushra_report`,
:mod:`.pairwise_report`, :mod:`.appropriateness_report`, :mod:`.acr_report`,
:mod:`.ranking_report`): the fewest participants a report computes over, a figure with what it
was computed over, the notices and caption notes about SIMULATED participants, the attention
checks' outcome, the head lines of the text report, and ``to_dict``'s JSON-ready data
(:func:`report_dict`). No Django.
"""

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from evaluation.analysis import screening

MIN_PARTICIPANTS = 2  # a report computes its statistics over at least this many


@dataclass(frozen=True)
class Figure:
    """One SVG figure and what it was computed over."""

    title: str
    caption: str
    svg: str


def inline_svg(svg: str) -> str:
    """The SVG element alone (no XML declaration or doctype), to sit inside an HTML page."""
    return svg[svg.index("<svg") :]


@dataclass(frozen=True)
class AttentionOutcome:
    """Every participant's attention-check answers in words, and who failed."""

    summary: dict[Hashable, str]  # participant -> "passed: answered 22, instructed 20; ..."
    failures: list[screening.AttentionFailure]  # ``participant`` is the participant

    @property
    def failed(self) -> set[Hashable]:
        return {failure.participant for failure in self.failures}


def attention_outcome(answers: Sequence[Mapping], tolerance: float) -> AttentionOutcome:
    """Judge ``answers`` (rows of ``participant``, ``position``, ``instructed``, ``score``, as
    :meth:`evaluation.models.Experiment.attention_rows` reads them) with
    :func:`evaluation.analysis.screening.attention_failures`: one answer more than ``tolerance`` off
    fails its participant; exactly ``tolerance`` off passes."""
    by_key = {(row["participant"], row["position"]): row for row in answers}
    failures = screening.attention_failures(
        {key: row["score"] for key, row in by_key.items()},
        {key: row["instructed"] for key, row in by_key.items()},
        tolerance,
    )
    failed_keys = {failure.participant: failure for failure in failures}
    summary: dict[Hashable, list[str]] = {}
    for key, row in by_key.items():
        verdict = "failed" if key in failed_keys else "passed"
        summary.setdefault(key[0], []).append(
            f"{verdict}: answered {row['score']:g}, instructed {row['instructed']:g}"
        )
    return AttentionOutcome(
        summary={participant: "; ".join(parts) for participant, parts in summary.items()},
        failures=[
            screening.AttentionFailure(key[0], f.instructed, f.answer, f.reason)
            for key, f in failed_keys.items()
        ],
    )


def data_note(n_simulated: int, n_participants: int) -> str:
    """What a caption says of simulated participants ("" when there are none)."""
    if not n_simulated:
        return ""
    if n_simulated == n_participants:
        return "SIMULATED participants"
    return f"{n_simulated} of {n_participants} participants SIMULATED"


def simulated_notice(n_simulated: int, n_participants: int) -> str:
    """The report's notice when simulated participants are among those it covers."""
    return (
        f"{n_simulated} of {n_participants} participants are SIMULATED "
        "(manage.py simulate_participants), not people: these figures show the method, "
        "not a result."
    )


def report_dict(results) -> dict:
    """A report dataclass as JSON-ready data (:func:`json_ready`), its figures left out: every
    design's ``to_dict``, which adds what its own report derives."""
    data = asdict(results)
    data.pop("figures")
    return json_ready(data)


def json_ready(value):
    """``value`` (dicts, lists, numbers) as JSON can hold it: keys as text, NaN and infinity as
    None, NumPy scalars as Python numbers."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.generic):
        return json_ready(value.item())
    return value


def head_lines(results) -> list[str]:
    """The first lines of any design's text report: its notices, and whom it covers."""
    lines = [f"NOTICE: {notice}" for notice in results.notices]
    if results.population:
        lines.append(f"Participants: {results.population}")
    if results.left_out:
        lines.append(f"  left out: {results.left_out}")
    return lines
