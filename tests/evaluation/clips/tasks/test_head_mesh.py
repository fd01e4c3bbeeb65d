"""An experiment's own head mesh: uploaded on its tasks page, checked with load_head, and drawn in
every clip the app renders for it afterwards (evaluation.admin.clip_pages, evaluation.clips.worker)."""

import io

import numpy as np
import pytest
import trimesh
from PIL import Image

from django.core.files.storage import default_storage
from django.core.files.uploadedfile import SimpleUploadedFile
from django.urls import reverse

from evaluation.clips import intake, worker
from evaluation.models import ClipJob, ExperimentHead
from tests.evaluation.clips.tasks.helpers import experiment_with_models

pytestmark = pytest.mark.django_db

SKIN = (200, 170, 150, 255)
NOSE = (20, 230, 40, 255)  # a green no part of the built-in head has


def green_nosed_head() -> bytes:
    """A GLB: an ellipsoid head, taller than deep (so +y is up by default), with a green box
    nose on its +z side (its face)."""
    head = trimesh.creation.icosphere(subdivisions=3, radius=0.1)
    head.apply_scale([1.0, 1.4, 1.0])
    head.visual.face_colors = SKIN
    nose = trimesh.creation.box(extents=[0.05, 0.05, 0.06])
    nose.apply_translation([0.0, 0.0, 0.11])
    nose.visual.face_colors = NOSE
    return trimesh.Scene([head, nose]).export(file_type="glb")


def green_pixels(image_bytes: bytes) -> int:
    rgb = np.asarray(Image.open(io.BytesIO(image_bytes)).convert("RGB")).astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(((g > r + 60) & (g > b + 60)).sum())


@pytest.fixture
def admin_client(client, django_user_model):
    client.force_login(django_user_model.objects.create_superuser("boss", password="pw"))
    return client


@pytest.fixture
def experiment():
    return experiment_with_models(recording=False)


def url(name, experiment):
    return reverse(f"admin:evaluation_{name}", args=[experiment.pk])


def stored_heads(media_root) -> list:
    folder = media_root / "jobs" / "heads"
    return sorted(folder.iterdir()) if folder.exists() else []


def upload(client, experiment, name: str, content: bytes, **fields):
    mesh = SimpleUploadedFile(name, content)
    data = {"mesh": mesh, "pivot": "", "up": "", "facing": "", "units": "m", **fields}
    return client.post(url("tasks_head", experiment), data, follow=True)


def test_a_good_mesh_is_stored_and_its_report_shown(admin_client, experiment, media_root):
    page = admin_client.get(url("experiment_tasks", experiment))
    assert b"The built-in head" in page.content
    answer = upload(admin_client, experiment, "agent.glb", green_nosed_head(), pivot="0 -0.1 0")
    assert answer.status_code == 200
    head = ExperimentHead.objects.get(experiment=experiment)
    assert head.original_name == "agent.glb" and head.pivot == [0.0, -0.1, 0.0]
    assert head.options() == {"units": "m", "pivot": [0.0, -0.1, 0.0]}
    assert default_storage.exists(head.mesh.name) and len(stored_heads(media_root)) == 1
    content = answer.content.decode()
    assert "every clip made from now on shows this head" in content
    assert "head mesh agent.glb: 2 mesh(es)" in content  # the report, without the temp path
    assert "up +y (default: the longest axis)" in content
    assert "pivot (0, -0.1, 0) in the file&#x27;s units (given)" in content
    # Back to the built-in head: the row and its file go.
    admin_client.post(url("tasks_head_remove", experiment), follow=True)
    assert not ExperimentHead.objects.exists() and stored_heads(media_root) == []


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("head.glb", b"\x00garbage, not a glTF binary" * 10, "head.glb: cannot be read as glb"),
        (
            "points.ply",
            trimesh.PointCloud(np.random.default_rng(0).random((20, 3))).export(file_type="ply"),
            "points.ply: its mesh has no faces",
        ),
        ("head.fbx", b"Kaydara FBX Binary", "head.fbx: a head mesh is .glb, .gltf, .obj, .ply"),
    ],
)
def test_a_bad_mesh_is_a_form_error_and_nothing_is_stored(
    admin_client, experiment, media_root, name, content, message
):
    answer = upload(admin_client, experiment, name, content)
    assert answer.status_code == 200
    text = answer.content.decode()
    assert message in text and "errorlist" in text and "upload." not in text
    assert not ExperimentHead.objects.exists() and stored_heads(media_root) == []


def test_a_bad_placement_is_a_form_error(admin_client, experiment, media_root):
    answer = upload(admin_client, experiment, "agent.glb", green_nosed_head(), pivot="1 2")
    assert b"the pivot is three numbers" in answer.content
    answer = upload(admin_client, experiment, "agent.glb", green_nosed_head(), up="+z", facing="-z")
    assert b"agent.glb: up (+z) and facing (-z) must be different axes" in answer.content
    assert not ExperimentHead.objects.exists() and stored_heads(media_root) == []


def test_the_head_does_not_change_while_clips_are_made(admin_client, experiment, media_root):
    intake.add_text_phrases(experiment, ["Yes."])  # queued jobs
    answer = upload(admin_client, experiment, "agent.glb", green_nosed_head())
    assert b"change the head when their tasks are done" in answer.content
    assert not ExperimentHead.objects.exists() and stored_heads(media_root) == []


@pytest.mark.slow
def test_clips_rendered_after_the_upload_show_the_mesh(admin_client, experiment):
    experiment.conditions.exclude(name="rnn").delete()  # one clip per phrase

    def render(text: str) -> bytes:
        (job,) = intake.add_text_phrases(experiment, [text], render={"size_px": 96})
        ClipJob.objects.filter(pk=job.pk).update(attempt=1)
        assert worker.run_job(job.pk, 1) == "published"
        return job.phrase.stimuli.get().poster.read()

    built_in = render("Yes, of course.")
    upload(admin_client, experiment, "agent.glb", green_nosed_head())
    assert ExperimentHead.objects.filter(experiment=experiment).exists()
    own = render("No, not today.")
    assert green_pixels(built_in) == 0
    assert green_pixels(own) > 30  # the nose, facing the camera on the poster (the rest pose)


def test_the_pipeline_reads_a_bad_mesh_as_a_clip_error(tmp_path):
    from stimuli import pipeline

    bad = tmp_path / "head.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\n")
    with pytest.raises(pipeline.ClipError, match="head.obj"):
        pipeline.load_head(bad, {})
    with pytest.raises(pipeline.ClipError, match="units must be one of"):
        pipeline.load_head(bad, {"units": "inch"})
