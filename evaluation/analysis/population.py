"""Whose ratings a report or an export covers: one choice, stated everywhere it is used.

By default the report page, its HTML file, every export and ``manage.py report`` /
``export_ratings`` cover the same people: participants who are not simulated and who completed
the survey. Two switches, with the same names on the report page, in the download links
(``?simulated=1``, ``?in_progress=1``) and in the commands (``--simulated``, ``--in-progress``),
add simulated participants (``manage.py simulate_participants``) and participants still taking
the survey. The experiment's screening then applies to whoever the population holds.

Why completed only by default: someone in the middle of the survey has rated some phrases and
not others, so while a study runs the design is unbalanced and the condition test changes from
a repeated-measures ANOVA to a mixed model, and every figure moves as people go on; the
report should describe the finished data unless the researcher asks for the rest.
"""

from collections.abc import Mapping
from dataclasses import dataclass

SWITCHES = ("simulated", "in_progress")
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("", "0", "false", "no", "off")


@dataclass(frozen=True)
class Population:
    """Which participants count: always people who completed the survey, plus simulated
    participants when ``simulated`` and participants still taking it when ``in_progress``."""

    simulated: bool = False
    in_progress: bool = False

    @classmethod
    def from_switches(cls, values: Mapping[str, str]) -> "Population":
        """The population a query string asks for (``simulated`` and ``in_progress``, each
        ``1``/``0``, ``true``/``false``, ``yes``/``no``, ``on``/``off`` or empty). Raises
        ValueError naming the switch and the value it cannot read."""
        chosen = {}
        for name in SWITCHES:
            value = str(values.get(name, "")).strip().lower()
            if value not in _TRUE + _FALSE:
                raise ValueError(
                    f"{name}={values.get(name)!r}: give 1 to include them or 0 to leave them out"
                )
            chosen[name] = value in _TRUE
        return cls(**chosen)

    def describe(self) -> str:
        """One line for captions and file headers: who is in and who is out."""
        who = "participants who completed the survey"
        if self.in_progress:
            who = "participants who completed the survey or are still taking it"
        if self.simulated:
            return f"{who}, simulated participants included (marked in the simulated column)"
        return f"{who}; simulated participants left out"

    def query(self) -> str:
        """The query string of this population's download links ("" for the default)."""
        parts = [f"{name}=1" for name in SWITCHES if getattr(self, name)]
        return "?" + "&".join(parts) if parts else ""

    def suffix(self) -> str:
        """What a download's file name adds for this population ("" for the default)."""
        parts = []
        if self.simulated:
            parts.append("-with-simulated")
        if self.in_progress:
            parts.append("-with-in-progress")
        return "".join(parts)

    def to_dict(self) -> dict:
        return {"simulated": self.simulated, "in_progress": self.in_progress}
