"""Files for the upload tests: real clips of chosen sizes, rates and codecs, and ZIPs of them."""

import csv
import io
import zipfile
from pathlib import Path

from django.core.files.uploadedfile import SimpleUploadedFile

from tests.evaluation.media import _CODECS, _TONE, _ffmpeg, make_clip


def draft_experiment():
    """A draft experiment with the study's four conditions and no phrases."""
    from evaluation.models import Condition, Experiment
    from tests.evaluation.factories import CONDITIONS

    experiment = Experiment.objects.create(slug="mine", title="My study", phrases_per_participant=2)
    for name, role in CONDITIONS:
        Condition.objects.create(experiment=experiment, name=name, role=role)
    return experiment


def make_variant(path: Path, duration_s=1.0, size="240x240", fps=25, audio=True) -> Path:
    """A test-pattern clip; the codec follows the suffix (H.264 for .mp4, VP9 for .webm)."""
    codecs = {".mp4": _CODECS[".mp4"], ".webm": _CODECS[".webm"]}[path.suffix]
    inputs = ["-f", "lavfi", "-i", f"testsrc=size={size}:rate={fps}:duration={duration_s}"]
    if audio:
        inputs += ["-f", "lavfi", "-i", _TONE.format(duration=duration_s)]
    else:
        codecs = [arg for arg in codecs if arg not in ("-c:a", "aac", "libopus")]
    _ffmpeg(*inputs, *codecs, "-t", str(duration_s), str(path))
    return path


def upload_set(folder: Path) -> dict[str, Path]:
    """Clips like the survey tests' (240x240, 25 fps, with audio) and clips that break a rule."""
    folder.mkdir(parents=True, exist_ok=True)
    files = {
        # 25 frames, and 26: sizes differ, lengths within the one-frame tolerance.
        "a": make_clip(folder / "a.mp4", 1.0),
        "b": make_clip(folder / "b.mp4", 1.04),
        "a_webm": make_clip(folder / "a.webm", 1.0),
        "long": make_clip(folder / "long.mp4", 1.4),  # 35 frames
        "large": make_variant(folder / "large.mp4", size="320x240"),
        "fast": make_variant(folder / "fast.mp4", duration_s=0.84, fps=30),  # 25 frames
        "silent": make_variant(folder / "silent.mp4", audio=False),
        "vp9": make_clip(folder / "vp9.webm", 1.0),
        "text": folder / "text.mp4",
    }
    files["text"].write_text("this is not a video\n")
    _ffmpeg("-i", str(files["a"]), "-frames:v", "1", str(folder / "poster.png"))
    files["poster"] = folder / "poster.png"
    return files


def uploaded(path: Path, name: str | None = None) -> SimpleUploadedFile:
    """``path`` as Django hands an uploaded file to a view."""
    return SimpleUploadedFile(name or path.name, path.read_bytes())


def csv_text(rows: list[list[str]], header=("phrase", "condition", "file")) -> str:
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(header)
    writer.writerows(rows)
    return out.getvalue()


def zip_upload(path: Path, members: dict, name: str = "clips.zip") -> SimpleUploadedFile:
    """A ZIP at ``path`` of ``{member name: a Path to copy, or str/bytes content}``, as uploaded."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for member, content in members.items():
            data = content.read_bytes() if isinstance(content, Path) else content
            # A ZipInfo keeps the name as given ("../x", "/x"), as a hostile archiver would.
            info = zipfile.ZipInfo(member)
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, data)
    return uploaded(path, name)
