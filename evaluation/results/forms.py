"""The forms of the staff's results pages."""

from django import forms


class ScreeningForm(forms.Form):
    """The post-screening rules of one experiment, as the report page edits them."""

    study_threshold = forms.FloatField(
        label="Study rule: exclude a participant whose mean reference score is below",
        required=False,
        min_value=0,
        max_value=100,
        help_text="Leave empty to switch the study's rule off.",
    )
    bs1534_reference = forms.BooleanField(
        label="BS.1534-3 reference rule (reference below 90 on more than 15 % of the phrases)",
        required=False,
    )
    bs1534_anchor = forms.BooleanField(
        label="BS.1534-3 anchor rule (anchor above 90 on more than 15 % of the phrases)",
        required=False,
    )
    attention_tolerance = forms.IntegerField(
        label="Attention checks: tolerance in score points", min_value=0, max_value=100
    )
    attention = forms.BooleanField(
        label="Exclude attention failures (an answer more than the tolerance off)",
        required=False,
    )

    @classmethod
    def initial_for(cls, experiment) -> dict:
        settings = experiment.screening_settings()
        return {
            "study_threshold": settings.study_threshold,
            "bs1534_reference": settings.bs1534_reference,
            "bs1534_anchor": settings.bs1534_anchor,
            "attention_tolerance": experiment.attention_tolerance,
            "attention": experiment.screen_attention,
        }
