"""Benchmark: how far the browser's measure of a whole play falls from the clip's length.

    python -m bench.bench_play_timing [--plays 60] [--rate 8] [--load 2]

The survey's page (static/js/phrase.js) reports when each play began and ended by the browser's
monotonic clock; the server refuses a play measured shorter than the clip less the tolerance
(evaluation/models/viewing.py, rule ``play_short``). This plays 1-s test clips one after another
in headless Chromium at ``--rate`` times their speed (the browser tests' clock scale is 8), with
``--load`` processes spinning on the CPU beside it, and prints, for each way of timing a play's
start, the median and the least of (measured - clip length) in viewing seconds (real seconds
times the rate) and how many plays the rule would refuse:

- ``playing``: the time the ``playing`` event's handler ran, less the element's ``currentTime``
  (what the page does);
- ``frame``: the first ``requestVideoFrameCallback`` after ``playing``: the frame's
  ``presentationTime`` less its ``mediaTime``, both taken by the browser when the frame was
  shown, however late the callback runs;
- ``earlier``: the earlier of the two.

The end is always the ``ended`` handler's time: a late handler only lengthens a play. On
2026-12-23 (docs/benchmarks.md) ``playing`` was never later than ``frame``, loaded or not, so the
page keeps the simpler one.
"""

import argparse
import multiprocessing
import os
import statistics
import tempfile
from pathlib import Path

TOLERANCE_S = 0.2  # evaluation.models.viewing.tolerance_s for a 1-s clip

PAGE = """<!doctype html><meta charset="utf-8"><title>play timing</title>
<video id="v" muted playsinline preload="auto" src="clip.mp4"></video>
<script>
const v = document.getElementById("v");
const now = () => performance.timeOrigin + performance.now();
window.plays = [];
window.playOnce = (rate) => new Promise((done) => {
  const play = {};
  v.playbackRate = rate;
  v.currentTime = 0;
  v.addEventListener("playing", () => {
    play.playing = now() - (v.currentTime * 1000) / v.playbackRate;
    v.requestVideoFrameCallback((_, m) => {
      play.frame = performance.timeOrigin + m.presentationTime - (m.mediaTime * 1000) / v.playbackRate;
    });
  }, { once: true });
  v.addEventListener("ended", () => { play.ended = now(); window.plays.push(play); done(); }, { once: true });
  v.play();
});
</script>"""


def spin(stop):
    while not stop.is_set():
        pass


def summary(errors: list[float]) -> str:
    refused = sum(e < -TOLERANCE_S for e in errors)
    return f"{statistics.median(errors):+8.3f} {min(errors):+8.3f} {refused:8d}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plays", type=int, default=60, help="plays of the 1-s clip")
    parser.add_argument("--rate", type=float, default=8.0, help="playbackRate (the clock scale)")
    parser.add_argument("--load", type=int, default=0, help="processes spinning on the CPU")
    args = parser.parse_args()
    if args.plays < 1 or args.rate <= 0 or args.load < 0:
        parser.error("--plays must be at least 1, --rate above 0, --load at least 0")

    from playwright.sync_api import sync_playwright

    from tests.evaluation.media import make_clip

    stop = multiprocessing.Event()
    spinners = [multiprocessing.Process(target=spin, args=(stop,)) for _ in range(args.load)]
    with tempfile.TemporaryDirectory() as folder:
        make_clip(Path(folder) / "clip.mp4", 1.0)
        (Path(folder) / "index.html").write_text(PAGE)
        for process in spinners:
            process.start()
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(
                    executable_path="/usr/bin/chromium",
                    args=["--autoplay-policy=no-user-gesture-required"],
                )
                page = browser.new_page()
                page.goto(Path(folder, "index.html").as_uri())
                page.wait_for_function("document.getElementById('v').readyState >= 3")
                for _ in range(args.plays):
                    page.evaluate("rate => window.playOnce(rate)", args.rate)
                plays = page.evaluate("window.plays")
                duration = page.evaluate("document.getElementById('v').duration")
                browser.close()
        finally:
            stop.set()
            for process in spinners:
                process.join()

    def errors(start_of) -> list[float]:
        return [((p["ended"] - start_of(p)) / 1000 * args.rate) - duration for p in plays]

    print(
        f"{len(plays)} plays of a {duration:.3f}-s clip at rate {args.rate:g}, "
        f"{args.load} spinning processes, {os.cpu_count()} CPUs; viewing seconds, "
        f"refused = shorter than the clip by more than {TOLERANCE_S} s"
    )
    print(f"  {'start taken from':18s} {'median':>8s} {'least':>8s} {'refused':>8s}")
    print(f"  {'playing':18s} {summary(errors(lambda p: p['playing']))}")
    print(f"  {'frame':18s} {summary(errors(lambda p: p.get('frame', p['playing'])))}")
    print(
        f"  {'earlier':18s} {summary(errors(lambda p: min(p['playing'], p.get('frame', p['playing']))))}"
    )
    late = [(p["playing"] - p["frame"]) / 1000 * args.rate for p in plays if "frame" in p]
    if late:
        print(
            f"  playing later than frame by: median {statistics.median(late):+.3f}, most {max(late):+.3f}"
        )


if __name__ == "__main__":
    main()
