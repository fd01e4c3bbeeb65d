"""What a participant does in the browser, step by step, with the mouse or with the keyboard."""

from playwright.sync_api import Page, expect
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

LETTERS = ["A", "B", "C", "D"]


def open_survey(page: Page, live_server, experiment, query: str = "") -> None:
    page.goto(live_server.url + experiment.get_absolute_url() + query)


def consent_and_start_with_mouse(page: Page) -> None:
    page.get_by_label("I have read the information above").check()
    page.get_by_role("button", name="Agree and continue").click()
    page.get_by_role("button", name="Start").click()
    expect(page.locator("#progress")).to_contain_text("Phrase 1 /")


# What a clip's element says of itself, for a failure message.
CLIP_STATE = """(letter) => { const v = document.getElementById('video-' + letter);
  return {status: document.getElementById('status-' + letter).textContent, paused: v.paused,
          ended: v.ended, currentTime: v.currentTime, readyState: v.readyState,
          networkState: v.networkState, error: v.error && [v.error.code, v.error.message],
          src: v.currentSrc}; }"""


def clip_state(page: Page, letter: str) -> dict:
    return page.evaluate(CLIP_STATE, letter)


def wait_for_end(page: Page, letter: str) -> None:
    """Wait until clip ``letter`` has played to its end (its slider is enabled then); a selector
    wait notices at once, where ``expect`` polls at growing intervals of up to a second. A
    timeout says what the clip's element was doing."""
    try:
        page.locator(f"#score-{letter}:enabled").wait_for()
    except PlaywrightTimeoutError:
        raise AssertionError(f"clip {letter} never ended: {clip_state(page, letter)}") from None


def watch_clip_with_mouse(page: Page, letter: str) -> None:
    """Play clip ``letter`` and wait for its end."""
    page.get_by_role("button", name=f"Play clip {letter}").click()
    wait_for_end(page, letter)


def watch_every_clip_with_mouse(page: Page) -> None:
    """Play the clips one after another, each to its end: starting one pauses the others."""
    for letter in LETTERS:
        watch_clip_with_mouse(page, letter)


def rate_clip_with_mouse(page: Page, letter: str, fraction: float) -> int:
    """Click clip ``letter``'s slider at ``fraction`` of its width; returns the value it shows."""
    slider = page.get_by_label(f"Clip {letter} rating")
    slider.scroll_into_view_if_needed()
    box = slider.bounding_box()
    page.mouse.click(box["x"] + fraction * box["width"], box["y"] + box["height"] / 2)
    value = int(slider.input_value())
    expect(page.locator(f"#value-{letter}")).to_have_text(f"Rating: {value}")
    return value


def rate_with_mouse(page: Page, fractions: list[float]) -> list[int]:
    """Click each slider at ``fraction`` of its width; returns the values the sliders show."""
    return [rate_clip_with_mouse(page, x, f) for x, f in zip(LETTERS, fractions, strict=True)]


def submit_and_wait(page: Page) -> None:
    """Press Submit and wait for the next page (Submit first sends the reports still waiting)."""
    with page.expect_navigation():
        page.get_by_role("button", name="Submit").click()


# The reports the page's outbox keeps in sessionStorage, not yet acknowledged by the server.
OUTBOX_SIZE = (
    "() => Object.keys(sessionStorage).filter(k => k.startsWith('headmotion-outbox:'))"
    ".map(k => JSON.parse(sessionStorage.getItem(k)).reports.length).reduce((a, b) => a + b, 0)"
)


def outbox_size(page: Page) -> int:
    return page.evaluate(OUTBOX_SIZE)


def wait_for_script(page: Page, predicate: str, timeout_s: float = 15.0) -> None:
    """Until the function ``predicate`` holds in the page. Not ``wait_for_function``: its polling
    evaluates a string, which the page's content-security policy forbids (no 'unsafe-eval')."""
    for _ in range(int(timeout_s * 20)):
        if page.evaluate(predicate):
            return
        page.wait_for_timeout(50)
    raise AssertionError(f"never held: {predicate}")


def wait_for_empty_outbox(page: Page) -> None:
    """Until every report the page made (a slider's goes 300 ms after its last move) is
    acknowledged by the server."""
    page.wait_for_timeout(400)
    wait_for_script(page, f"() => ({OUTBOX_SIZE})() === 0")


def force_submit(page: Page) -> None:
    """Post the page's form around its Submit button (disabled until every clip is played and
    rated), as a script could; waits for the server's answer."""
    with page.expect_navigation():
        page.evaluate(
            "() => HTMLFormElement.prototype.submit.call(document.getElementById('rating-form'))"
        )


def rate_and_submit_with_mouse(page: Page, fractions: list[float]) -> list[int]:
    values = rate_with_mouse(page, fractions)
    submit_and_wait(page)
    return values


def tab_to(page: Page, selector: str, limit: int = 40) -> None:
    """Press Tab until the focused element matches ``selector``."""
    for _ in range(limit):
        page.keyboard.press("Tab")
        if page.evaluate("s => document.activeElement.matches(s)", selector):
            return
    raise AssertionError(f"Tab never reached {selector}")


def consent_and_start_with_keyboard(page: Page) -> None:
    tab_to(page, "#consent")
    page.keyboard.press("Space")
    tab_to(page, "button[type=submit]")
    page.keyboard.press("Enter")
    page.wait_for_url("**/p/**")
    tab_to(page, "button[type=submit]")
    page.keyboard.press("Enter")
    expect(page.locator("#progress")).to_contain_text("Phrase 1 /")


def watch_and_rate_with_keyboard(page: Page, steps: list[int]) -> list[int]:
    """Play every clip with Space, each to its end, then move each slider ``steps`` arrow presses
    from its start; a step of 0 keeps the start value with the clip's Keep button."""
    for letter in LETTERS:
        tab_to(page, f"#play-{letter}")
        page.keyboard.press("Space")
        wait_for_end(page, letter)
    values = []
    for letter, step in zip(LETTERS, steps, strict=True):
        if step == 0:
            tab_to(page, f"#keep-{letter}")
            page.keyboard.press("Space")  # focus moves on to the slider
            expect(page.locator(f"#score-{letter}")).to_be_focused()
        else:
            tab_to(page, f"#score-{letter}")
        for _ in range(abs(step)):
            page.keyboard.press("ArrowRight" if step > 0 else "ArrowLeft")
        values.append(int(page.locator(f"#score-{letter}").input_value()))
        expect(page.locator(f"#value-{letter}")).to_have_text(f"Rating: {values[-1]}")
    tab_to(page, "#submit")
    return values


def tokens_on_page(page: Page) -> list[str]:
    """The clip tokens in the order the page shows them (from the mp4 sources)."""
    sources = page.locator("video source[type='video/mp4']").evaluate_all(
        "els => els.map(e => e.getAttribute('src'))"
    )
    return [src.rsplit("/", 1)[-1].removesuffix(".mp4") for src in sources]
