"""Simulated participants: each goes through the survey as the survey's own pages make a browser
do it (templates/evaluation/*.html, static/js/phrase.js).

One participant, in order:

1. ``GET /s/<experiment>/`` (consent), ``POST`` it with ``consent=on`` and the CSRF token;
2. ``GET /p/<code>/`` (instructions), ``POST .../start/``;
3. per phrase page: ``GET /p/<code>/`` (the page), the stylesheet and script once (a browser
   caches them), every clip's poster and its video (the first ``<source>``, as Chromium picks
   WebM) with ``Range: bytes=0-`` as ``preload="auto"`` does, read to the end; then, one clip at
   a time as the page allows, the play's ``start`` report, a wait for the clip's length, its
   ``end`` report and the slider's value (``.../clips/<letter>/``), each numbered from the
   page's ``data-seq`` and carrying the client's clock as the page's do; then the page's
   ``POST`` with every ``score_<letter>``, its ``seq_<letter>`` and the token; the server
   answers 302 to ``/p/<code>/``;
4. the end page with the completion code.

Every step reads what the server sent (the page is parsed for its clips, report URLs and play
numbers), so a reload after a failure resumes where the server says, as a browser would: a
request that fails (no connection, 5xx, timeout) is retried with a growing pause until
``retry_window_s`` has passed since the failures began, and the participant then starts over
from ``/p/<code>/``. The wait per clip is its length divided by the clock scale the server was
given (:mod:`bench.load.server`); at scale 1 this is honest pacing.

What the clients saw goes into a :class:`Ledger`: the pages the server answered as stored (a
302 to the participant's page) with the scores sent, which :mod:`bench.load.database` then
checks against the database.
"""

import asyncio
import random
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from html.parser import HTMLParser

import aiohttp

BROWSER_CONNECTIONS = 6  # Chromium's limit of connections per host (HTTP/1.1)
REQUEST_TIMEOUT_S = 30.0


@dataclass
class Clip:
    letter: str
    report_url: str
    plays: int  # the last play number the server knows of (data-plays)
    poster: str | None = None
    sources: list[str] = field(default_factory=list)


@dataclass
class Page:
    """What the bench reads from an HTML page the server sent."""

    kind: str = "other"  # consent, instructions, phrase, done, other
    csrf: str = ""
    seq: int = 0  # the last report number the server knows of (the form's data-seq)
    form_action: str = ""
    position: int = 0
    clips: list[Clip] = field(default_factory=list)
    assets: list[str] = field(default_factory=list)
    completion_code: str = ""


class _PageParser(HTMLParser):
    def __init__(self):
        super().__init__()
        self.page = Page()
        self._text_target = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        classes = (a.get("class") or "").split()
        page = self.page
        if tag == "input" and a.get("name") == "csrfmiddlewaretoken":
            page.csrf = a.get("value", "")
        elif tag == "input" and a.get("name") == "consent":
            page.kind = "consent"
        elif tag == "form" and a.get("id") == "rating-form":
            page.kind, page.form_action = "phrase", a.get("action", "")
            page.seq = int(a.get("data-seq", "0"))
        elif tag == "form" and (a.get("action") or "").endswith("/start/"):
            page.kind, page.form_action = "instructions", a["action"]
        elif tag == "section" and "clip" in classes:
            page.clips.append(Clip(a["data-letter"], a["data-report-url"], int(a["data-plays"])))
        elif tag == "video" and page.clips:
            page.clips[-1].poster = a.get("poster")
        elif tag == "source" and page.clips:
            page.clips[-1].sources.append(a["src"])
        elif tag == "link" and a.get("rel") == "stylesheet":
            page.assets.append(a["href"])
        elif tag == "script" and a.get("src"):
            page.assets.append(a["src"])
        elif a.get("id") in ("progress", "completion-code"):
            self._text_target = a["id"]

    def handle_data(self, data):
        if self._text_target == "progress":  # "Phrase 3 / 9"
            self.page.position = int(data.split("/")[0].split()[-1])
        elif self._text_target == "completion-code":
            self.page.kind, self.page.completion_code = "done", data.strip()
        self._text_target = None


def parse_page(html: str) -> Page:
    parser = _PageParser()
    parser.feed(html)
    return parser.page


@dataclass
class Sample:
    kind: str  # page, submit, event, media, static
    latency_s: float
    status: int
    at_s: float  # seconds since the run began, at the answer
    size_bytes: int = 0


@dataclass
class Ledger:
    """What the clients saw, for :func:`bench.load.database.verify`."""

    stored: dict = field(default_factory=lambda: defaultdict(dict))  # code -> {pos: {X: score}}
    complete: set = field(default_factory=set)

    def to_json(self) -> dict:
        return {
            "participants": {
                code: {"stored": {str(p): s for p, s in pages.items()}}
                for code, pages in self.stored.items()
            }
        }


@dataclass
class Run:
    """Shared by every participant of one run: the target, the pacing and what was seen."""

    base_url: str
    experiment: str
    durations_s: dict  # media token -> clip length in seconds
    clock_scale: float = 1.0
    retry_window_s: float = 60.0
    samples: list = field(default_factory=list)
    errors: Counter = field(default_factory=Counter)  # "kind: what" -> times
    ledger: Ledger = field(default_factory=Ledger)
    started: float = field(default_factory=time.monotonic)

    def clip_wait_s(self, clip: Clip) -> float:
        """Seconds of real time the clip's play lasts for the server's (scaled) clock."""
        token = clip.sources[0].rsplit("/", 1)[1].split(".")[0]
        return self.durations_s[token] / self.clock_scale


class TransientError(Exception):
    """A request that did not get a usable answer (no connection, 5xx, 429, timeout)."""


class Participant:
    """One simulated participant; :meth:`run` takes them from consent to the end page."""

    def __init__(self, run: Run, index: int, seed: int = 0):
        self.run = run
        self.index = index
        self.random = random.Random(f"{seed}-{index}")
        self.code = ""
        self.assets_fetched = False
        self.session: aiohttp.ClientSession | None = None

    async def request(self, kind: str, method: str, path: str, **kwargs) -> tuple[int, dict, bytes]:
        """One request, retried on transient failures; returns (status, headers, body)."""
        run = self.run
        url = path if path.startswith("http") else run.base_url + path
        failing_since = None
        pause_s = 0.1
        while True:
            began = time.monotonic()
            try:
                async with self.session.request(
                    method, url, allow_redirects=False, **kwargs
                ) as answer:
                    body = await answer.read()
                    status, headers = answer.status, answer.headers
                if status >= 500 or status == 429:
                    raise TransientError(f"HTTP {status}")
            except (TimeoutError, aiohttp.ClientError, TransientError) as error:
                name = str(error) if isinstance(error, TransientError) else type(error).__name__
                run.errors[f"{kind}: {name}"] += 1
                failing_since = failing_since or began
                if time.monotonic() - failing_since > run.retry_window_s:
                    raise TransientError(f"{kind} {method} gave up after retries") from error
                await asyncio.sleep(pause_s)
                pause_s = min(pause_s * 2, 2.0)
                continue
            now = time.monotonic()
            run.samples.append(Sample(kind, now - began, status, now - run.started, len(body)))
            return status, headers, body

    async def page(self) -> Page:
        status, _, body = await self.request("page", "GET", f"/p/{self.code}/")
        if status != 200:
            raise RuntimeError(f"participant page answered {status}")
        return parse_page(body.decode())

    async def enrol(self) -> None:
        entry = f"/s/{self.run.experiment}/"
        status, _, body = await self.request("page", "GET", entry)
        consent = parse_page(body.decode())
        if status != 200 or consent.kind != "consent":
            raise RuntimeError(f"consent page answered {status}")
        form = {"csrfmiddlewaretoken": consent.csrf, "consent": "on"}
        status, headers, _ = await self.request("submit", "POST", entry, data=form)
        if status != 302:
            raise RuntimeError(f"consent answered {status}")
        self.code = headers["Location"].rstrip("/").rsplit("/", 1)[1]
        self.run.ledger.stored.setdefault(self.code, {})  # in the ledger even with no page stored

    async def fetch_media(self, page: Page) -> None:
        """The assets once, then every poster and video of the page at once (preload)."""
        fetches = []
        if not self.assets_fetched:
            fetches += [self.request("static", "GET", url) for url in page.assets]
            self.assets_fetched = True
        for clip in page.clips:
            if clip.poster:
                fetches.append(self.request("media", "GET", clip.poster))
            ranged = {"Range": "bytes=0-"}
            fetches.append(self.request("media", "GET", clip.sources[0], headers=ranged))
        for status, _, _ in await asyncio.gather(*fetches):
            if status not in (200, 206):
                raise RuntimeError(f"media answered {status}")

    async def report(self, clip: Clip, csrf: str, **fields) -> None:
        data = {"csrfmiddlewaretoken": csrf, **{k: str(v) for k, v in fields.items()}}
        status, _, _ = await self.request("event", "POST", clip.report_url, data=data)
        if status != 204:
            raise RuntimeError(f"clip report answered {status}")

    def score(self, position: int, letter: str) -> int:
        """The same score for a page's clip on every try, so a resubmit sends the same."""
        return random.Random(f"{self.index}-{position}-{letter}").randint(0, 100)

    async def rate(self, page: Page) -> None:
        """Play every clip and set its slider, reporting as the page's script does: each
        report numbered, with the client's clock scaled back to the server's viewing clock."""
        await self.fetch_media(page)
        scores, seqs = {}, {}
        seq = page.seq

        async def report(clip: Clip, **fields) -> int:
            nonlocal seq
            seq += 1
            await self.report(clip, page.csrf, seq=seq, **fields)
            return seq

        for clip in page.clips:  # one clip plays at a time
            play = clip.plays + 1
            began_ms = time.time() * 1000
            await report(clip, event="start", play=play, client_ms=f"{began_ms:.1f}")
            await asyncio.sleep(self.run.clip_wait_s(clip))
            # The page plays at playbackRate = the clock scale, and measures real time.
            ended_ms = began_ms + self.run.clip_wait_s(clip) * 1000
            covered_s = self.run.clip_wait_s(clip) * self.run.clock_scale
            await report(
                clip, event="end", play=play, client_ms=f"{max(ended_ms, time.time() * 1000):.1f}",
                covered_s=f"{covered_s:.3f}",
            )  # fmt: skip
            scores[clip.letter] = self.score(page.position, clip.letter)
            seqs[clip.letter] = await report(clip, event="slider", value=scores[clip.letter])
        form = {"csrfmiddlewaretoken": page.csrf}
        form.update({f"score_{letter}": str(score) for letter, score in scores.items()})
        form.update({f"seq_{letter}": str(number) for letter, number in seqs.items()})
        status, headers, _ = await self.request("submit", "POST", page.form_action, data=form)
        if status != 302:
            raise RuntimeError(f"page {page.position} answered {status}")
        self.run.ledger.stored[self.code][page.position] = scores

    async def step(self) -> bool:
        """Load the participant's page and do what it asks; True once at the end page."""
        page = await self.page()
        if page.kind == "instructions":
            form = {"csrfmiddlewaretoken": page.csrf}
            status, _, _ = await self.request("submit", "POST", page.form_action, data=form)
            if status != 302:
                raise RuntimeError(f"start answered {status}")
        elif page.kind == "phrase":
            await self.rate(page)
        elif page.kind == "done":
            self.run.ledger.complete.add(self.code)
            return True
        else:
            raise RuntimeError("an unexpected page")
        return False

    async def run_through(self, attempts: int = 20) -> None:
        """From consent to the end page; after a failure, starts over from ``/p/<code>/``."""
        jar = aiohttp.CookieJar(unsafe=True)  # unsafe: accept cookies from 127.0.0.1
        connector = aiohttp.TCPConnector(limit=BROWSER_CONNECTIONS)
        timeout = aiohttp.ClientTimeout(total=REQUEST_TIMEOUT_S)
        async with aiohttp.ClientSession(
            cookie_jar=jar, connector=connector, timeout=timeout
        ) as self.session:
            for _ in range(attempts):
                try:
                    if not self.code:
                        await self.enrol()
                    while not await self.step():
                        pass
                    return
                except (TransientError, RuntimeError) as error:
                    self.run.errors[f"participant restarted: {error}"] += 1
                    await asyncio.sleep(0.5)
        raise RuntimeError(f"participant {self.index} did not finish in {attempts} attempts")


async def run_participants(run: Run, count: int, ramp_s: float, seed: int = 0) -> list:
    """``count`` participants, their starts spread evenly over ``ramp_s`` seconds; returns each
    one's exception or None."""

    async def one(index: int):
        await asyncio.sleep(ramp_s * index / max(count, 1))
        await Participant(run, index, seed).run_through()

    return await asyncio.gather(*(one(i) for i in range(count)), return_exceptions=True)
