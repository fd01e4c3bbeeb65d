"""``make demo``: build what the study's survey needs, then serve it on http://127.0.0.1:8000.

1. the procedural corpus's test split, where the study's phrases come from (var/corpus; the
   same 235 utterances as the whole build's, in about 20 s the first time) - PROCEDURAL DATA;
2. the trained models (committed under models/; docs/models.md says why), checked against the
   test split's fingerprint that they record;
3. the database (var/db.sqlite3), an admin account and the study's experiment
   (``stimuli.study.definition``: its conditions, their models, 9 test phrases);
4. the study's stimuli, 9 phrases x 4 conditions, made by the app's own background tasks
   (``evaluation.clips.tasks``): enqueued, then run by two worker processes (``manage.py db_worker
   --batch``, one per core), as a researcher's clips are; the same phrases and conditions as a
   speech appropriateness experiment (``head-motion-2017-appropriateness``), whose mismatched
   clips the tasks make too (``evaluation.clips.mismatches``), and as pairwise preference and
   single-stimulus and ranking experiments (``head-motion-2017-pairwise``, ``-acr``,
   ``-ranking``: the same clips); with DEMO_SIMULATED=N, N SIMULATED
   participants in each (``manage.py simulate_participants``) so that the reports have data;
5. the background workers (django-tasks' db_worker, one per core) and the web server (gunicorn).

Everything already built is reused, so a second run starts in seconds. Ctrl-C stops both
processes.

On your own recordings (docs/recordings.md: "The whole study on your own recordings"), HEADMOTION_CORPUS
names the imported corpus and HEADMOTION_MODELS the models trained on it (``make demo
CORPUS=... MODELS=...`` sets both); nothing procedural is built then, and models trained on
other data are refused. ``--phrases``, ``--min-s`` and ``--max-s`` choose fewer or other phrases
than the study's 9 of 5 to 9 s.
"""

import argparse
import json
import os
import secrets
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

from stimuli.study import MAX_S, MIN_S, N_PHRASES, default_out_dir
from synthesis import paths

# The project's default folders (synthesis.paths), resolved against the project root.
ROOT = Path(__file__).resolve().parent.parent
VAR = ROOT / paths.var_dir()
CORPUS = ROOT / paths.corpus_dir()
MODELS = ROOT / paths.models_dir()
STIMULI = ROOT / default_out_dir()
PASSWORD_FILE = VAR / "demo" / "admin-password.txt"
# Task worker processes, one per core of the two-core machine: each runs one task (one render)
# at a time, so at most one render runs per core.
WORKERS = int(os.environ.get("DEMO_WORKERS", "2"))
WATCH_S = 2.0  # how often the demo looks for a task worker that has died
ADDRESS = os.environ.get("DEMO_ADDRESS", "127.0.0.1:8000")
# Opt-in: DEMO_SIMULATED=20 adds 20 SIMULATED participants (once), so the report has data.
SIMULATED_VARIABLE = "DEMO_SIMULATED"
# As docs/deployment.md says: two workers for two cores, threads so that streaming
# clips (each page preloads every clip) does not hold a whole worker.
GUNICORN_ARGS = [
    "-c", "config/gunicorn.py",  # the keep-alive every deployment shares
    "config.wsgi:application",
    "--bind", ADDRESS,
    "--workers", "2",
    "--threads", "4",
    "--access-logfile", "-",
    "--graceful-timeout", "10",
]  # fmt: skip


def _shown(path: Path) -> Path:
    """``path`` relative to the project when it is inside it (HEADMOTION_VAR_DIR may be outside)."""
    return path.relative_to(ROOT) if path.is_relative_to(ROOT) else path


def say(message: str) -> None:
    print(f"[demo] {message}", flush=True)


def run(*args: str) -> None:
    subprocess.run([sys.executable, *args], cwd=ROOT, check=True)


def ensure_corpus() -> bool:
    """Build the procedural corpus's test split unless there is a corpus (whole, or that split);
    returns whether it is procedural. ``make models`` builds the whole corpus over it."""
    from synthesis.cli.common import progress_bar
    from synthesis.corpus.store import Corpus, build_procedural, format_summary

    if (CORPUS / "manifest.json").exists():
        say(f"corpus: reusing {_shown(CORPUS)}")
        return Corpus.open(CORPUS).procedural
    if os.environ.get("HEADMOTION_CORPUS"):
        raise SystemExit(
            f"error: {CORPUS} (HEADMOTION_CORPUS) is not a corpus; import your recordings into it "
            f"first: python -m synthesis corpus import RECORDINGS/ --out {CORPUS}"
        )
    say("corpus: building the procedural corpus's test split, the study's phrases (about 20 s)")
    started = time.monotonic()
    build_procedural(CORPUS, split="test", progress=progress_bar(None, "procedural test split"))
    say(f"corpus: built in {time.monotonic() - started:.0f} s")
    print(format_summary(Corpus.open(CORPUS).summary()))
    return True


def _train_command(name: str) -> str:
    """How to train ``name`` on this corpus, into HEADMOTION_MODELS or else beside the corpus's
    var folder (never over the committed checkpoints)."""
    corpus = f" --corpus {_shown(CORPUS)}" if os.environ.get("HEADMOTION_CORPUS") else ""
    if os.environ.get("HEADMOTION_MODELS"):
        return f"`python -m synthesis train --model {name}{corpus} --out {_shown(MODELS / f'{name}.pt')}`"
    models = _shown(VAR / "models")
    return (
        f"`python -m synthesis train --model {name}{corpus} --out {models / f'{name}.pt'}`, then "
        f"`make demo MODELS={models}` (or HEADMOTION_MODELS={models})"
    )


def trained_on(checkpoint: dict, corpus) -> tuple[str, str]:
    """``(recorded, built)``: the fingerprint of the corpus ``checkpoint`` was trained on and
    ``corpus``'s, both of the test split (what the survey shows) when the checkpoint records
    it, else of the whole corpus (checkpoints from before they recorded their splits')."""
    recorded = checkpoint.get("split_fingerprints", {}).get("test")
    if recorded:
        return recorded, corpus.fingerprint("test")
    return checkpoint.get("data_fingerprint"), corpus.fingerprint()


def ensure_models(procedural: bool) -> None:
    """Check that rnn.pt and encdec.pt are there and were trained on this corpus: on the same
    test split (the study's phrases), which a demo's one-split build has as the whole build.

    On the procedural corpus other training data is only warned about; on your own corpus it is
    refused (the survey would compare your recordings with models of other data), and the
    error says how to train them.
    """
    from synthesis.corpus.store import Corpus
    from synthesis.learning.checkpoints import read_checkpoint

    corpus = Corpus.open(CORPUS)
    for name in ("rnn", "encdec"):
        path = MODELS / f"{name}.pt"
        how = "`make models`" if procedural else _train_command(name)
        if not path.exists():
            raise SystemExit(f"error: {path} is missing; train it with {how}")
        recorded, built = trained_on(read_checkpoint(path), corpus)
        if recorded == built:
            continue
        message = (
            f"{path} was trained on corpus {recorded}, this corpus is {built}; "
            f"train it on this one with {how}"
        )
        if not procedural:
            raise SystemExit(f"error: {message}")
        say(f"warning: {message} for matching results")
    committed = "" if os.environ.get("HEADMOTION_MODELS") else " (the committed checkpoints)"
    say(f"models: using {_shown(MODELS)}{committed}")


def ensure_django() -> None:
    """Migrate and create the admin account (its password kept in PASSWORD_FILE)."""
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
    run("manage.py", "migrate", "--no-input", "-v", "0")
    import django

    django.setup()
    from django.contrib.auth import get_user_model

    User = get_user_model()
    if not PASSWORD_FILE.exists():
        PASSWORD_FILE.parent.mkdir(parents=True, exist_ok=True)
        PASSWORD_FILE.write_text(secrets.token_urlsafe(12) + "\n")
    password = PASSWORD_FILE.read_text().strip()
    admin, created = User.objects.get_or_create(
        username="admin", defaults={"is_staff": True, "is_superuser": True}
    )
    if created or not admin.check_password(password):
        admin.set_password(password)
        admin.save()
    say(f"admin: http://{ADDRESS}/admin/  user admin  password {password}")


def _complete(experiment, definition) -> bool:
    """Whether every clip of the study's phrases and conditions is published (clips a researcher
    added to the experiment since do not count)."""
    from evaluation.models import Stimulus

    expected = len(definition.phrases) * len(definition.conditions)
    published = Stimulus.objects.filter(
        phrase__experiment=experiment,
        phrase__key__in=[p.key for p in definition.phrases],
        condition__name__in=[c[0] for c in definition.conditions],
    ).count()
    return published == expected


def other_designs() -> list[tuple[str, str]]:
    """``(key, name)`` of every design the study's phrases and clips are served again in besides
    its own (the default): those with mismatched clips to make first, their tasks the longest."""
    from evaluation.designs import DEFAULT, DESIGNS

    others = [design for key, design in DESIGNS.items() if key != DEFAULT]
    others.sort(key=lambda design: not design.makes_mismatches)
    return [(design.key, design.name) for design in others]


def ensure_experiment(definition) -> str:
    """The study's experiment with every clip made; returns the participant link's path.

    Reused when its stamp (what the clips are made from) is unchanged and every clip is there.
    Otherwise it is made again by the tasks, keeping its participant link, unless it has
    responses: then it is kept as it is, with a warning (responses are never thrown away).
    """
    from evaluation import actions
    from evaluation.models import Experiment

    stamp_path = STIMULI / "stamp.json"
    existing = Experiment.objects.filter(slug=definition.slug).first()
    same = stamp_path.exists() and json.loads(stamp_path.read_text()) == definition.stamp
    if existing is not None and same and _complete(existing, definition):
        say(f"stimuli: reusing the experiment's {existing.clip_jobs.count()} clips")
    elif existing is not None and existing.has_responses():
        say("warning: the stimuli would be made again but the experiment has responses; keeping it")
    else:
        code = None
        if existing is not None:
            say("experiment: making it again (its stimuli changed or are incomplete; no responses)")
            code = existing.code
            actions.delete_experiment(existing)
        stamp_path.unlink(missing_ok=True)
        make_stimuli(definition, code)
        stamp_path.write_text(json.dumps(definition.stamp, indent=2) + "\n")
    experiment = Experiment.objects.get(slug=definition.slug)
    if experiment.status != Experiment.Status.OPEN:
        experiment.status = Experiment.Status.OPEN
        experiment.save(update_fields=["status"])
    return f"/s/{experiment.code}/"


def start_workers(*extra: str) -> list[subprocess.Popen]:
    """WORKERS task worker processes: one task at a time each, so one render per core, and each
    with one llvmpipe rasteriser thread (LP_NUM_THREADS=1 unless set: renderer/batch.py, docs/
    encoding.md) so that the workers do not oversubscribe the cores."""
    return [start_worker(*extra) for _ in range(WORKERS)]


def start_worker(*extra: str) -> subprocess.Popen:
    command = [sys.executable, "manage.py", "db_worker", "--no-startup-delay", *extra]
    return subprocess.Popen(command, cwd=ROOT, env=worker_env())


def restart_dead_workers(workers: list[subprocess.Popen]) -> int:
    """Start a new worker in place of each one that has exited (killed, out of memory, a
    crash), saying so; returns how many were restarted. The clip a dead worker was rendering is
    queued again by the live workers' heartbeats (evaluation.clips.heartbeat)."""
    restarted = 0
    for i, process in enumerate(workers):
        code = process.poll()
        if code is None:
            continue
        how = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
        say(f"a task worker stopped ({how}); starting another")
        workers[i] = start_worker()
        restarted += 1
    return restarted


def worker_env() -> dict[str, str]:
    """This process's environment with LP_NUM_THREADS=1 added, unless the user set it."""
    return {**os.environ, "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS", "1")}


def make_stimuli(definition, code: str | None) -> None:
    """Create the experiment from the study's definition and run its clip tasks to the end."""
    from evaluation.clips import study, tasks
    from evaluation.models import ClipJob

    started = time.monotonic()
    jobs = study.create_from_definition(definition, code=code)
    for job in jobs:
        tasks.enqueue(job)
    say(
        f"stimuli: {len(jobs)} clip tasks ({len(definition.phrases)} phrases x "
        f"{len(definition.conditions)} conditions), run by {WORKERS} worker processes"
    )
    workers = start_workers("--batch", "--interval", "0.2", "--verbosity", "0")
    shown = -1
    while any(w.poll() is None for w in workers):
        done = ClipJob.objects.filter(
            experiment__slug=definition.slug, status__in=["rendered", "done"]
        ).count()
        if done != shown:
            say(f"  rendered {done}/{len(jobs)}")
            shown = done
        time.sleep(1)
    failed = ClipJob.objects.filter(experiment__slug=definition.slug).exclude(status="done")
    if failed.exists():
        problems = "; ".join(f"{job}: {job.error or 'not run'}" for job in failed)
        raise SystemExit(f"error: clips not made: {problems}")
    say(f"stimuli: {len(jobs)} clips made and published in {time.monotonic() - started:.0f} s")


# A clip job still on its way (ClipJob.Status): queued, rendering, or waiting for its phrase.
MAKING = ("queued", "running", "rendered")


def ensure_design(definition, design: str) -> tuple[str, bool]:
    """The study's phrases and conditions again as a ``design`` experiment (docs/designs.md),
    slug ``<study>-<design>``: its clips copied from the study's experiment and, for speech
    appropriateness, its mismatched clips drawn and queued for the clip tasks
    (evaluation.clips.mismatches), which the serving workers make while the survey is up
    (:func:`finish_design` opens it once they are done). Reused while the study's stamp is
    unchanged and it is ready; kept, with a warning, once it has responses. Returns the
    participant link's path and whether clips are still to be made."""
    from evaluation import actions
    from evaluation.clips import mismatches, readiness, study
    from evaluation.models import Experiment

    slug = f"{definition.slug}-{design}"
    stamp_path = STIMULI / f"{design}-stamp.json"
    same = stamp_path.exists() and json.loads(stamp_path.read_text()) == definition.stamp
    existing = Experiment.objects.filter(slug=slug).first()
    if existing is not None and same and not readiness.check(existing):
        say(f"{design}: reusing {slug}")
    elif existing is not None and existing.has_responses():
        say(f"warning: {slug} would be made again but has responses; keeping it")
    elif same and existing and existing.clip_jobs.filter(status__in=MAKING).exists():
        say(f"{design}: {slug}'s clips are still being made; the workers go on with them")
        return f"/s/{existing.code}/", True
    else:
        started, code = time.monotonic(), existing.code if existing else None
        if existing is not None:
            actions.delete_experiment(existing)
        stamp_path.unlink(missing_ok=True)
        source = Experiment.objects.get(slug=definition.slug)
        copy = study.copy_experiment(source, slug=slug, design=design, code=code)
        stamp_path.write_text(json.dumps(definition.stamp, indent=2) + "\n")
        if copy.design_kind.makes_mismatches:
            added = mismatches.add_mismatches(copy)
            say(
                f"{design}: {len(added.jobs)} mismatched clip tasks queued; the workers make them "
                "while the survey is up, and its link opens once they are done"
            )
            return f"/s/{copy.code}/", True
        finish_design(slug)
        say(f"{design}: {slug} made in {time.monotonic() - started:.0f} s")
    return _opened(slug), False


def finish_design(slug: str, simulated: int = 0) -> bool:
    """Open ``slug`` once its clips are all made (and add ``simulated`` participants); whether
    it is open. A clip task that failed stops the demo with its error."""
    from evaluation.clips import readiness
    from evaluation.models import ClipJob, Experiment

    experiment = Experiment.objects.get(slug=slug)
    if problems := readiness.check(experiment):
        jobs = ClipJob.objects.filter(experiment=experiment)
        if failed := list(jobs.filter(status=ClipJob.Status.FAILED)):
            errors = "; ".join(f"{job}: {job.error}" for job in failed)
            raise SystemExit(f"error: {slug} is not ready: {' '.join(problems)} {errors}")
        return False
    _opened(slug)
    ensure_simulated(slug, simulated)
    return True


def _opened(slug: str) -> str:
    """Open ``slug`` if it is not; its participant link's path."""
    from evaluation.models import Experiment

    experiment = Experiment.objects.get(slug=slug)
    if experiment.status != Experiment.Status.OPEN:
        experiment.status = Experiment.Status.OPEN
        experiment.save(update_fields=["status"])
    return f"/s/{experiment.code}/"


def simulated_count() -> int:
    """``DEMO_SIMULATED`` as a whole number of participants (0 when unset); fails loudly."""
    text = os.environ.get(SIMULATED_VARIABLE, "0").strip() or "0"
    try:
        count = int(text)
    except ValueError:
        count = -1
    if count < 0:
        raise SystemExit(f"error: {SIMULATED_VARIABLE} must be a whole number >= 0, got {text!r}")
    return count


def ensure_simulated(slug: str, count: int) -> None:
    """Add ``count`` simulated participants to ``slug`` unless it has some already."""
    from evaluation.models import Participant

    if count == 0:
        return
    if Participant.objects.filter(experiment__slug=slug, simulated=True).exists():
        say(f"simulated participants: already in {slug}, keeping them")
        return
    say(f"simulated participants: adding {count} to {slug} (SIMULATED DATA, for the report)")
    run("manage.py", "simulate_participants", slug, "--n", str(count))


def wait_until_up(url: str, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.3)
    raise SystemExit(f"error: the server did not answer on {url} within {timeout_s:.0f} s")


def _stop(signum, frame):
    raise KeyboardInterrupt


def serve(link: str, procedural: bool, pending=(), simulated: int = 0) -> int:
    """Serve the survey until Ctrl-C. ``pending`` are ``(slug, label, link)`` of experiments
    whose clips the workers are still making: each opens (with its ``simulated`` participants)
    once they are done."""
    # Ctrl-C (SIGINT) and SIGTERM both stop the server and the worker.
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    run("manage.py", "collectstatic", "--no-input", "-v", "0")  # WhiteNoise serves them
    workers = start_workers()
    server = subprocess.Popen([sys.executable, "-m", "gunicorn", *GUNICORN_ARGS], cwd=ROOT)
    try:
        wait_until_up(f"http://{ADDRESS}{link}")
        say(
            "the survey is up"
            + (" (results on this corpus are on PROCEDURAL DATA)" if procedural else f" ({CORPUS})")
        )
        say(f"participant link: http://{ADDRESS}{link}")
        say(f"researcher admin: http://{ADDRESS}/admin/ (password in {_shown(PASSWORD_FILE)})")
        say("Ctrl-C stops the server and the workers")
        pending, started = list(pending), time.monotonic()
        while server.poll() is None:
            restart_dead_workers(workers)
            for item in list(pending):
                slug, label, path = item
                if finish_design(slug, simulated):
                    pending.remove(item)
                    made_s = time.monotonic() - started
                    say(
                        f"{label}: its clips are made ({made_s:.0f} s), open: http://{ADDRESS}{path}"
                    )
            time.sleep(WATCH_S)
        return server.returncode
    except KeyboardInterrupt:
        return 0
    finally:
        for process in (server, *workers):
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        for process in (server, *workers):
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m scripts.demo", description=__doc__)
    parser.add_argument(
        "--phrases", type=int, default=N_PHRASES, help="test phrases (default %(default)s)"
    )
    parser.add_argument(
        "--min-s", type=float, default=MIN_S, help="shortest phrase, s (default %(default)s)"
    )
    parser.add_argument(
        "--max-s", type=float, default=MAX_S, help="longest phrase, s (default %(default)s)"
    )
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    sys.path.insert(0, str(ROOT))
    os.chdir(ROOT)
    started = time.monotonic()
    simulated = simulated_count()  # before the long builds, so a bad value fails at once
    procedural = ensure_corpus()
    ensure_models(procedural)
    from stimuli.study import STUDY_SLUG, StimuliError, definition

    try:
        study = definition(
            CORPUS, MODELS, STIMULI, n_phrases=args.phrases, min_s=args.min_s, max_s=args.max_s
        )
    except StimuliError as error:
        raise SystemExit(
            f"error: {error}; ask for fewer or other phrases with "
            'DEMO_ARGS="--phrases N --min-s S --max-s S"'
        ) from None
    ensure_django()
    link = ensure_experiment(study)
    ensure_simulated(STUDY_SLUG, simulated)
    slugs, pending = [STUDY_SLUG], []
    for design, label in other_designs():
        path, making = ensure_design(study, design)
        slug = f"{STUDY_SLUG}-{design}"
        slugs.append(slug)
        if making:
            pending.append((slug, label, path))
            say(f"{label}: http://{ADDRESS}{path} (opens once its clips are made)")
        else:
            ensure_simulated(slug, simulated)
            say(f"{label}: http://{ADDRESS}{path}")
    if simulated:
        for slug in slugs:
            say(f"report: http://{ADDRESS}/staff/experiments/{slug}/report/?simulated=1")
    say(f"ready in {time.monotonic() - started:.0f} s")
    return serve(link, procedural, pending, simulated)


if __name__ == "__main__":
    sys.exit(main())
