"""The forms of the experiment's clip task pages (:mod:`evaluation.admin.clip_pages`)."""

import tempfile
from pathlib import Path

from django import forms

from evaluation.clips import intake
from evaluation.models import ConditionMotion, Experiment
from renderer.mesh import AXES, FORMATS, UNITS_M
from stimuli import pipeline
from stimuli.study import CONDITIONS
from synthesis import paths
from synthesis.motion.files import SUFFIXES as MOTION_SUFFIXES

MOTION_UPLOAD_SUFFIXES = tuple(s for s in MOTION_SUFFIXES if s != ".npy")  # .npy has no fps
RECORDING = "recording"


class MultipleFileInput(forms.ClearableFileInput):
    allow_multiple_selected = True


class MultipleFileField(forms.FileField):
    def clean(self, data, initial=None):
        files = data if isinstance(data, list | tuple) else [data] if data else []
        return [super(MultipleFileField, self).clean(f, initial) for f in files]


class TextPhrasesForm(forms.Form):
    phrases = forms.CharField(
        widget=forms.Textarea(attrs={"rows": 4, "cols": 70}),
        required=False,
        help_text="One phrase per line; eSpeak NG speaks each and times its words.",
    )
    table = forms.FileField(
        label="or a CSV",
        required=False,
        help_text="Columns text, and optionally audio and timings: file names of a WAV and of "
        "its word timings (TextGrid, TSV/CSV or JSON) among the files below.",
    )
    files = MultipleFileField(
        label="audio and timings files", required=False, widget=MultipleFileInput()
    )
    without_recordings = forms.BooleanField(
        label="make the other conditions' clips anyway",
        required=False,
        help_text="A condition whose motion is the recording gets no clip from typed text (it "
        'has no recording): upload its motion under "Clips from motion files".',
    )

    def clean(self):
        data = super().clean()
        if not data.get("phrases", "").strip() and not data.get("table"):
            raise forms.ValidationError("Write phrases, one per line, or choose a CSV.")
        return data


class MotionForm(forms.Form):
    key = forms.SlugField(label="phrase key", max_length=100)
    text = forms.CharField(required=False, help_text="For a new phrase: its transcript.")
    condition = forms.ModelChoiceField(queryset=None)
    motion = forms.FileField(help_text="BVH, CSV or NPZ (synthesis.motion.files).")
    audio = forms.FileField(
        label="audio (WAV)", required=False, help_text="Required for a new phrase."
    )

    def __init__(self, *args, experiment: Experiment, **kwargs):
        super().__init__(*args, **kwargs)
        self.fields["condition"].queryset = experiment.conditions.all()

    def clean_motion(self):
        motion = self.cleaned_data["motion"]
        if Path(motion.name).suffix.lower() not in MOTION_UPLOAD_SUFFIXES:
            raise forms.ValidationError(
                f"{motion.name}: a motion file is {', '.join(MOTION_UPLOAD_SUFFIXES)}"
            )
        return motion


def default_choice(condition_name: str, choices: list[tuple[str, str]]) -> str:
    """What a condition that has not said what makes its motion starts on: the model of its
    name (the checkpoint named after it first), else the model the study's condition of that
    name used (``random_rnn`` -> ``rnn_random_words``, :data:`stimuli.study.CONDITIONS`), else
    the recording."""
    study = {name: model for name, _role, model in CONDITIONS}
    for wanted in (condition_name, study.get(condition_name)):
        found = [f"{n}:{c}" for n, c in choices if n == wanted]
        if found:
            own = f"{wanted}:{wanted}.pt"
            return own if own in found else found[0]
    return RECORDING


class ConditionModelsForm(forms.Form):
    """One choice per condition: the recording, or a model and its checkpoint. A condition
    that has not chosen yet starts on :func:`default_choice`."""

    def __init__(self, *args, experiment: Experiment, **kwargs):
        super().__init__(*args, **kwargs)
        sources = intake.motion_sources(experiment)
        models = pipeline.model_choices(paths.models_dir())
        choices = [(RECORDING, "the recording (uploaded motion files)")] + [
            (f"{name}:{checkpoint}", f"{name} ({checkpoint})") for name, checkpoint in models
        ]
        self.conditions = list(experiment.conditions.all())
        for condition in self.conditions:
            source = sources.get(condition.pk)
            if source is None:
                initial = default_choice(condition.name, models)
            elif source.model_name:
                initial = f"{source.model_name}:{source.checkpoint or source.model_name + '.pt'}"
            else:
                initial = RECORDING
            self.fields[f"condition_{condition.pk}"] = forms.ChoiceField(
                label=condition.name, choices=choices, initial=initial
            )

    @classmethod
    def sent_with(cls, data, experiment: Experiment) -> "ConditionModelsForm":
        """The form bound to ``data`` (the text form's post), a condition that ``data`` leaves
        out keeping what it has now: a post without the choices changes none."""
        data = data.copy()
        for name, field in cls(experiment=experiment).fields.items():
            data.setdefault(name, field.initial)
        return cls(data, experiment=experiment)

    def recording_names(self) -> list[str]:
        """The conditions chosen to show the recording: typed text makes no clip of theirs."""
        return [
            c.name for c in self.conditions if self.cleaned_data[f"condition_{c.pk}"] == RECORDING
        ]

    def save(self) -> None:
        for condition in self.conditions:
            value = self.cleaned_data[f"condition_{condition.pk}"]
            model, _, checkpoint = value.partition(":") if value != RECORDING else ("", "", "")
            ConditionMotion.objects.update_or_create(
                condition=condition, defaults={"model_name": model, "checkpoint": checkpoint}
            )


class HeadMeshForm(forms.Form):
    """A head mesh file and how to place it; checked with :func:`renderer.mesh.load_head`."""

    mesh = forms.FileField(
        label="head mesh",
        help_text="One file: GLB (or a glTF with its data embedded), OBJ or PLY, at most "
        "300 000 faces. An OBJ's .mtl and textures cannot come with it: to keep its materials, "
        "export the mesh as GLB (Blender: File > Export > glTF 2.0, .glb).",
    )
    pivot = forms.CharField(
        required=False,
        help_text="x y z: the point the head turns about (the top of the neck), in the file's "
        "coordinates and units. Empty: a quarter of the mesh's height above its lowest point.",
    )
    up = forms.ChoiceField(
        required=False, choices=[("", "default: the longest axis")] + [(a, a) for a in AXES]
    )
    facing = forms.ChoiceField(
        required=False,
        choices=[("", "default: +z, or -y for a z-up mesh")] + [(a, a) for a in AXES],
    )
    units = forms.ChoiceField(choices=[(u, u) for u in UNITS_M], initial="m")

    def clean_mesh(self):
        mesh = self.cleaned_data["mesh"]
        if Path(mesh.name).suffix.lower() not in FORMATS:
            raise forms.ValidationError(
                f"{mesh.name}: a head mesh is {', '.join(FORMATS)}, one file"
            )
        return mesh

    def clean_pivot(self):
        text = self.cleaned_data["pivot"].replace(",", " ").split()
        if not text:
            return None
        try:
            pivot = [float(v) for v in text]
        except ValueError:
            pivot = []
        if len(pivot) != 3:
            raise forms.ValidationError("the pivot is three numbers, x y z")
        return pivot

    def options(self) -> dict:
        """load_head's keyword arguments, as JSON values (empty choices left out)."""
        data = self.cleaned_data
        options = {"units": data["units"]}
        if data["pivot"] is not None:
            options["pivot"] = data["pivot"]
        options.update({k: data[k] for k in ("up", "facing") if data[k]})
        return options

    def clean(self):
        data = super().clean()
        if self.errors:
            return data
        mesh = data["mesh"]
        with tempfile.TemporaryDirectory(prefix="head-") as folder:
            local = Path(folder, "upload" + Path(mesh.name).suffix.lower())
            with open(local, "wb") as out:
                for chunk in mesh.chunks():
                    out.write(chunk)
            mesh.seek(0)
            try:
                head = pipeline.load_head(local, self.options())
            except pipeline.ClipError as error:
                raise forms.ValidationError(str(error).replace(str(local), mesh.name)) from None
            self.report = head.report.replace(str(local), mesh.name)
        return data
