"""``manage.py add_attention_checks SLUG --scores 20 80 (--render | --from DIR)``.

Adds one attention check per score: a clip that shows "Set this slider to <score>", rendered
with the project's renderer (``--render``) or read from ``DIR/attention-<score>.mp4`` (with
``.webm`` and ``.png`` next to it when present). Each participant enrolled afterwards meets
every check once, each on its own page drawn from their order seed.

In the other designs a check is a page of its own: on a pair page one side says "Choose this
clip: much better" (``--scores 100``); a single-stimulus check says "Answer: Poor" (``--scores
25``: 0 Bad, 25 Poor, 50 Fair, 75 Good, 100 Excellent). docs/designs.md says how each is judged.
"""

import tempfile
from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from evaluation.clips.attention_checks import add_check
from evaluation.models import Experiment
from renderer.instructions import score_problem


class Command(BaseCommand):
    help = "Add attention checks (clips that show the score to set) to an experiment."

    def add_arguments(self, parser):
        parser.add_argument("slug", help="the experiment's slug")
        parser.add_argument(
            "--scores", type=int, nargs="+", required=True, help="the instructed scores (0..100)"
        )
        source = parser.add_mutually_exclusive_group(required=True)
        source.add_argument(
            "--render", action="store_true", help="render the clips with renderer.attention"
        )
        source.add_argument(
            "--from", dest="folder", type=Path, help="a folder with attention-<score>.mp4 files"
        )
        parser.add_argument(
            "--duration-s", type=float, default=6.0, help="length of a rendered clip (seconds)"
        )
        parser.add_argument(
            "--size-px", type=int, default=480, help="frame size of a rendered clip (pixels)"
        )

    def handle(self, *args, slug, scores, render, folder, duration_s, size_px, **options):
        experiment = Experiment.objects.filter(slug=slug).first()
        if experiment is None:
            raise CommandError(f"no experiment with the slug {slug!r}")
        if problems := [p for p in (score_problem(s, experiment.design) for s in scores) if p]:
            raise CommandError("; ".join(problems))
        if experiment.design == Experiment.Design.MUSHRA and experiment.slider_start in scores:
            raise CommandError(
                f"{experiment.slider_start} is where the sliders start: a participant who keeps "
                "the starting value would pass without reading the check"
            )
        with tempfile.TemporaryDirectory() as work:
            for score in scores:
                if render:
                    files = self.render(score, Path(work), duration_s, size_px, experiment.design)
                else:
                    files = self.found(score, folder)
                try:
                    check = add_check(experiment, score, files)
                except ValueError as error:
                    raise CommandError(str(error)) from None
                self.stdout.write(
                    f"Added an attention check asking for {score} "
                    f"({check.frame_count} frames, {check.duration_s:.2f} s)."
                )

    def render(self, score, work: Path, duration_s: float, size_px: int, design: str) -> dict:
        from renderer.attention import render_attention_clip  # OpenGL: only when rendering
        from renderer.render import RenderSettings

        try:
            settings = RenderSettings(size_px=size_px)
            clip = render_attention_clip(
                score,
                work,
                duration_s=duration_s,
                stem=f"attention-{score}",
                settings=settings,
                design=design,
            )
        except (ValueError, RuntimeError) as error:
            raise CommandError(f"rendering the check for {score} failed: {error}") from None
        return {"mp4": clip.mp4, "webm": clip.webm, "poster": clip.poster}

    def found(self, score, folder: Path) -> dict[str, Path]:
        files = {
            kind: folder / f"attention-{score}{suffix}"
            for kind, suffix in (("mp4", ".mp4"), ("webm", ".webm"), ("poster", ".png"))
        }
        if not files["mp4"].is_file():
            raise CommandError(f"no such file: {files['mp4']}")
        return {kind: path for kind, path in files.items() if path.is_file()}
