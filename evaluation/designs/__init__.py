"""The study designs, one module each, and the one list of them (:data:`DESIGNS`), after
healthchecks' ``hc/integrations/<kind>/``: code that is not about one design asks the design
object for what it needs (``DESIGNS[experiment.design].question``); it never tests the key.

- :mod:`.base`: what a design is (:class:`~.base.Design`) and the parts several share (pages of
  two clips, checks on pages of their own, the storing of scores and of pair answers);
- :mod:`.mushra`, :mod:`.pairwise`, :mod:`.appropriateness`, :mod:`.acr`, :mod:`.ranking`:
  each design;
- :mod:`.forms`: the answer forms; :mod:`.workload`: what the consent page promises.

Adding a design is a new module here and one entry in :data:`DESIGNS` (docs/designs.md).
"""

from evaluation.designs import acr, appropriateness, mushra, pairwise, ranking
from evaluation.designs.base import Design

# Key -> design, in the order the admin lists them; the model's choices and constraint, the
# manifest check, the admin, the downloads and the reports read this.
DESIGNS: dict[str, Design] = {
    design.key: design
    for design in (
        mushra.DESIGN,
        pairwise.DESIGN,
        appropriateness.DESIGN,
        acr.DESIGN,
        ranking.DESIGN,
    )
}
DEFAULT = mushra.DESIGN.key  # a new experiment's, and a manifest's that names none
CHOICES = [(key, design.label) for key, design in DESIGNS.items()]


def design_of(experiment) -> Design:
    """The design object of ``experiment`` (anything with a ``design`` key)."""
    return DESIGNS[experiment.design]
