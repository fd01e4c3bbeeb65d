"""``manage.py add_attention_checks SLUG --scores 20 80 (--render | --from DIR)``.

Adds one attention check per score: a clip that shows "Set this slider to <score>", rendered
with the project's renderer (``--render``) or read from ``DIR/attention-<score>.mp4`` (with
``.webm`` and ``.png`` next to it when present). Each participant enrolled afterwards meets
every check once, each on its own page drawn from their order seed.

A rendered check takes the length of the clips it stands among: it is rendered at each phrase's
length (``evaluation.clips.attention_checks.add_rendered_check``), so that on no page is it the
clip of another length; ``--duration-s`` renders one length for every phrase instead, with a
warning where that sets it apart.

In the other designs a check is a page of its own: on a pair page one side says "Choose this
clip: much better" (``--scores 100``); a single-stimulus check says "Answer: Poor" (``--scores
25``: 0 Bad, 25 Poor, 50 Fair, 75 Good, 100 Excellent). docs/designs.md says how each is judged.
"""

import tempfile
from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from evaluation.clips.attention_checks import (
    MIN_READABLE_S,
    add_check,
    add_rendered_check,
    length_warnings,
    phrase_lengths_s,
)
from evaluation.models import Experiment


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
            "--duration-s",
            type=float,
            help="one length for every phrase's rendered clip (seconds); by default each "
            "phrase's check is rendered at that phrase's length",
        )
        parser.add_argument(
            "--size-px", type=int, default=480, help="frame size of a rendered clip (pixels)"
        )

    def handle(self, *args, slug, scores, render, folder, duration_s, size_px, **options):
        experiment = Experiment.objects.filter(slug=slug).first()
        if experiment is None:
            raise CommandError(f"no experiment with the slug {slug!r}")
        if problems := experiment.design_kind.check_problems(experiment, scores):
            raise CommandError("; ".join(problems))
        if render and duration_s is None and (short := self.short_phrases(experiment)):
            self.stderr.write(
                f"Warning: {short} phrase(s) last under {MIN_READABLE_S:g} s; their checks are "
                "as long (so as not to stand out), which leaves little time to read the words."
            )
        with tempfile.TemporaryDirectory() as work:
            for score in scores:
                try:
                    if render and duration_s is None:
                        check = add_rendered_check(
                            experiment,
                            score,
                            lambda seconds, score=score: self.render(
                                score, Path(work), seconds, size_px, experiment
                            ),
                        )
                    else:
                        files = (
                            self.render(score, Path(work), duration_s, size_px, experiment)
                            if render
                            else self.found(score, folder)
                        )
                        check = add_check(experiment, score, files)
                except ValueError as error:
                    raise CommandError(str(error)) from None
                self.stdout.write(
                    f"Added an attention check asking for {score} ({self.lengths(check)})."
                )
        for warning in length_warnings(experiment):
            self.stderr.write(f"Warning: {warning}")

    @staticmethod
    def lengths(check) -> str:
        """The check's length, or the range of its per-phrase lengths."""
        frames = sorted(
            {clip.frame_count for clip in check.clips.select_related("attention_check")}
        )
        if len(frames) > 1:
            return f"{frames[0]}-{frames[-1]} frames, each phrase's at that phrase's length"
        return f"{check.frame_count} frames, {check.duration_s:.2f} s"

    @staticmethod
    def short_phrases(experiment) -> int:
        return sum(1 for s in phrase_lengths_s(experiment).values() if s < MIN_READABLE_S)

    def render(self, score, work: Path, duration_s: float, size_px: int, experiment) -> dict:
        from renderer.attention import render_attention_clip  # OpenGL: only when rendering
        from renderer.render import RenderSettings

        try:
            settings = RenderSettings(size_px=size_px)
            clip = render_attention_clip(
                score,
                work,
                duration_s=duration_s,
                stem=f"attention-{score}-{round(duration_s * 1000)}ms",
                settings=settings,
                words=experiment.design_kind.instruction(score),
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
