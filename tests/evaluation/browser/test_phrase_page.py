"""One phrase page in Chromium: what the server records of it, and what it shows back."""

import re

import pytest
from playwright.sync_api import expect

from evaluation.models import ClipEvent, Rating, Response, SliderValue
from tests.evaluation.browser.survey_steps import (
    consent_and_start_with_mouse,
    force_submit,
    open_survey,
    rate_clip_with_mouse,
    rate_with_mouse,
    submit_and_wait,
    wait_for_empty_outbox,
    wait_for_end,
    wait_for_script,
    watch_clip_with_mouse,
    watch_every_clip_with_mouse,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


def paused(page, letter) -> bool:
    return page.evaluate(f"() => document.getElementById('video-{letter}').paused")


def wait_until(page, holds, what: str) -> None:
    """Until ``holds()`` is true of the database (the page's reports are on their way), 5 s."""
    for _ in range(50):
        if holds():
            return
        page.wait_for_timeout(100)
    raise AssertionError(f"never: {what}")


def token_of(page, letter) -> str:
    src = page.locator(f"#video-{letter} source[type='video/mp4']").get_attribute("src")
    return src.rsplit("/", 1)[-1].removesuffix(".mp4")


def test_a_reload_keeps_the_played_clips_and_the_values_set(page, live_server, survey):
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    watch_clip_with_mouse(page, "A")
    watch_clip_with_mouse(page, "C")
    value_a = rate_clip_with_mouse(page, "A", 0.8)
    page.get_by_role("button", name="Keep 50 as clip C's rating").click()
    expect(page.locator("#value-C")).to_have_text("Rating: 50")
    # A slider report goes 300 ms after the last move, a Keep at once.
    wait_until(page, lambda: SliderValue.objects.count() == 2, "two slider values recorded")
    page.reload()
    for letter, value in (("A", value_a), ("C", 50)):
        expect(page.get_by_label(f"Clip {letter} rating")).to_be_enabled()
        expect(page.get_by_label(f"Clip {letter} rating")).to_have_value(str(value))
        expect(page.locator(f"#value-{letter}")).to_have_text(f"Rating: {value}")
        expect(page.get_by_role("button", name=f"Replay clip {letter}")).to_be_visible()
    for letter in ("B", "D"):
        expect(page.get_by_label(f"Clip {letter} rating")).to_be_disabled()
        expect(page.locator(f"#value-{letter}")).to_have_text("Not rated yet")
    watch_clip_with_mouse(page, "B")
    watch_clip_with_mouse(page, "D")
    value_b, value_d = (rate_clip_with_mouse(page, x, f) for x, f in (("B", 0.1), ("D", 0.3)))
    submit_and_wait(page)
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    assert sorted(Rating.objects.values_list("score", flat=True)) == sorted(
        [value_a, value_b, 50, value_d]
    )


def test_starting_a_clip_pauses_the_one_playing(page, live_server, survey, real_time):
    # Real time: at the sped-up clock clip B would end before the test looks at it.
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    page.get_by_role("button", name="Play clip A").click()
    expect(page.get_by_role("button", name="Pause clip A")).to_be_visible()
    page.get_by_role("button", name="Play clip B").click()
    expect(page.locator("#status-A")).to_have_text("Clip A is paused.")
    assert paused(page, "A") and not paused(page, "B")
    expect(page.get_by_role("button", name="Play clip A")).to_be_visible()
    wait_for_end(page, "B")
    expect(page.get_by_label("Clip A rating")).to_be_disabled()
    # Resuming A goes on with the same play: one start, then its end.
    page.get_by_role("button", name="Play clip A").click()
    wait_for_end(page, "A")
    events_a = ClipEvent.objects.filter(stimulus__token=token_of(page, "A"))
    wait_until(page, lambda: events_a.filter(kind="end").exists(), "clip A's end recorded")
    assert list(events_a.values_list("kind", "play")) == [("start", 1), ("end", 1)]


def test_submit_is_enabled_only_once_every_clip_is_played_and_rated(page, live_server, survey):
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    submit = page.get_by_role("button", name="Submit")
    expect(submit).to_be_disabled()
    watch_every_clip_with_mouse(page)
    expect(page.locator("#value-C")).to_have_text("Not rated yet")
    values = {x: rate_clip_with_mouse(page, x, f) for x, f in (("A", 0.2), ("B", 0.7), ("D", 0.9))}
    expect(submit).to_be_disabled()
    expect(page.locator("#submit-hint")).to_have_text(
        "Every clip has been played. Rate each one to enable Submit."
    )
    values["C"] = rate_clip_with_mouse(page, "C", 0.4)
    expect(submit).to_be_enabled()
    submit_and_wait(page)
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    assert sorted(Rating.objects.values_list("score", flat=True)) == sorted(values.values())


def test_a_slider_never_set_is_refused_by_the_server_and_the_page_kept(page, live_server, survey):
    """A page that posts its form around the disabled Submit: the server refuses, and the page
    comes back with every value set kept."""
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    watch_every_clip_with_mouse(page)
    values = {x: rate_clip_with_mouse(page, x, f) for x, f in (("A", 0.2), ("B", 0.7), ("D", 0.9))}
    wait_for_empty_outbox(page)
    force_submit(page)
    expect(page.get_by_role("alert")).to_contain_text(
        "Clip C: please rate it: move its slider, or press its Keep button"
    )
    assert Response.objects.count() == 0
    for letter, value in values.items():
        expect(page.get_by_label(f"Clip {letter} rating")).to_have_value(str(value))
    expect(page.get_by_label("Clip C rating")).to_be_enabled()
    expect(page.get_by_role("button", name="Submit")).to_be_disabled()
    rate_clip_with_mouse(page, "C", 0.4)
    submit_and_wait(page)
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")


def test_a_clip_played_fast_does_not_count(page, live_server, survey, real_time):
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    # Whatever sets the rate (an extension, the console), once playback has begun.
    page.evaluate(
        "() => { const v = document.getElementById('video-B');"
        " v.addEventListener('playing', () => { v.playbackRate = 4; }); }"
    )
    watch_every_clip_with_mouse(page)
    rate_with_mouse(page, [0.2, 0.4, 0.6, 0.8])
    submit_and_wait(page)
    # A quarter of the clip's length plus whatever the rate change was late by: 0.3 s or 0.4 s
    # on a loaded machine. What matters is that it is well short of 1.0 s.
    expect(page.get_by_role("alert")).to_contain_text(
        re.compile(r"Clip B: your browser measured its play as 0\.[2-6] s of a 1\.0 s clip\.")
    )
    expect(page.get_by_label("Clip B rating")).to_be_disabled()
    assert Response.objects.count() == 0


def test_a_clip_that_fails_to_load_says_so_and_loads_again(page, live_server, survey):
    open_survey(page, live_server, survey)
    page.route("**/m/*", lambda route: route.abort())
    consent_and_start_with_mouse(page)
    expect(page.locator("#status-A")).to_contain_text("Clip A could not be loaded.")
    page.unroute("**/m/*")
    page.get_by_role("button", name="Load clip A again").click()
    expect(page.locator("#status-A")).to_have_text("Clip A is ready to play.")
    expect(page.get_by_role("button", name="Load clip A again")).to_be_hidden()
    watch_clip_with_mouse(page, "A")


LIVE_REGIONS = (
    "[role=status]:not([aria-live=off]), [role=alert], [aria-live=polite], [aria-live=assertive],"
    " output:not([aria-live=off])"  # an <output> is a live region unless told otherwise
)


def test_one_live_region_speaks_and_a_slider_move_is_not_announced_twice(
    page, live_server, survey, real_time
):
    # Real time: at the sped-up clock "is playing" would give way to the end before it is read.
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    assert page.locator(LIVE_REGIONS).evaluate_all("els => els.map(e => e.id)") == ["announcer"]
    slider = page.get_by_label("Clip A rating")
    expect(slider).to_have_attribute("aria-valuetext", "Not rated yet")
    page.get_by_role("button", name="Play clip A").click()
    expect(page.locator("#announcer")).to_have_text("Clip A is playing.")
    wait_for_end(page, "A")
    spoken = "Clip A has been played to its end; its slider is enabled."
    expect(page.locator("#announcer")).to_have_text(spoken)
    slider.focus()
    page.keyboard.press("ArrowRight")
    expect(slider).to_have_attribute("aria-valuetext", "51")  # the slider speaks its value
    expect(page.locator("#value-A")).to_have_text("Rating: 51")  # shown, not spoken
    expect(page.locator("#announcer")).to_have_text(spoken)  # and nothing else speaks


def test_on_a_phone_each_clip_has_a_row_and_a_slider_of_at_least_300_px(
    browser, live_server, survey
):
    context = browser.new_context(
        viewport={"width": 390, "height": 844}, is_mobile=True, has_touch=True
    )
    page = context.new_page()
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    layout = page.evaluate(
        """() => Array.from(document.querySelectorAll('.clip')).map(clip => {
             const style = getComputedStyle(clip);
             const inner = clip.clientWidth - parseFloat(style.paddingLeft)
                           - parseFloat(style.paddingRight);
             const box = (s) => clip.querySelector(s).getBoundingClientRect();
             return {inner, slider: box('input[type=range]').width, button: box('button.play'),
                     status: box('.clip-status'), range: box('input[type=range]')};
           })"""
    )
    assert len(layout) == 4
    for clip in layout:
        assert abs(clip["slider"] - clip["inner"]) < 1
        assert clip["slider"] >= 300  # fine ratings need room: one clip per row on a phone
        assert clip["button"]["bottom"] <= clip["status"]["top"] < clip["range"]["top"]
    assert len({round(clip["range"]["left"]) for clip in layout}) == 1  # one column
    assert layout[0]["range"]["bottom"] < 844  # the first clip's slider is on screen
    page.keyboard.press("Tab")
    ring = page.evaluate("() => getComputedStyle(document.activeElement).outlineColor")
    assert ring == "rgb(180, 83, 9)"  # #b45309, 5.0:1 on white (see survey.css)
    context.close()


def test_with_captions_chromium_reads_each_clips_track_as_the_phrases_words(
    page, live_server, survey
):
    survey.captions = True
    survey.save()
    survey.phrases.update(timings=[["Good", 0.1, 0.4], ["morning", 0.45, 0.9]])
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    cues = """letter => {
        const track = document.getElementById('video-' + letter).textTracks[0];
        if (!track || !track.cues || !track.cues.length) return null;
        return Array.from(track.cues).map(c => [c.startTime, c.endTime, c.text]);
    }"""
    for letter in ("A", "B", "C", "D"):
        # wait_for_script, not wait_for_function: its polling evals a string, which the page's
        # content-security policy refuses (this test failed so on 2026-12-24)
        wait_for_script(page, f"() => ({cues})('{letter}') !== null", timeout_s=10)
        assert page.evaluate(cues, letter) == [[0.1, 0.9, "Good morning"]]
