"""Property-based: malformed and hostile requests at every participant endpoint answer below 500
and store nothing (issue 13: "gets 4xx, never 500, and nothing stored").

The fuzz never produces a fully watched page (no clip is played to its end with honest timing),
so no request it makes may add a Response or a Rating; the counts are checked after each one.
"""

from urllib.parse import quote, urlencode

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from django.test import Client

from evaluation.models import Rating, Response, Stimulus


def mostly(real, other):
    """``real`` about two times in three, else ``other``."""
    return st.sampled_from([True, True, False]).flatmap(lambda pick: real if pick else other)


# Text with the awkward parts over-represented: NUL, line breaks, form syntax,
# a bidi override, emoji, the replacement character.
NASTY = st.sampled_from(["\x00", "\r\n", "%", "&", "=", "é", "\u202e", "\U0001f600", "\ufffd"])
hostile_text = st.one_of(
    st.text(max_size=40),
    st.lists(st.one_of(NASTY, st.text(max_size=3)), max_size=12).map("".join),
)
numberish = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
    st.sampled_from(["", "50", "1e3", "NaN", "inf", "-0", "0x10", "50.5", " 50 ", "٥٠", "9" * 400]),
    hostile_text,
)
FIELD_NAMES = ["consent", "score_A", "score_B", "score_C", "score_D", "score_Z", "event", "play",
               "value", "answer", "seq", "csrfmiddlewaretoken", "PROLIFIC_PID"]  # fmt: skip
field_name = mostly(st.sampled_from(FIELD_NAMES), hostile_text)
field_value = st.one_of(numberish, st.sampled_from(["on", "start", "end", "slider", "true"]))
# A list of pairs so that a field can come twice (or more).
form_pairs = st.lists(st.tuples(field_name, field_value), max_size=12)
content_types = st.one_of(
    st.sampled_from([
        "application/x-www-form-urlencoded",
        "application/x-www-form-urlencoded; charset=latin-1",
        "application/x-www-form-urlencoded; charset=utf-16",
        "application/x-www-form-urlencoded; charset=no-such-charset",
        "multipart/form-data",
        "multipart/form-data; boundary=",
        "multipart/form-data; boundary=x",
        "application/json",
        "text/plain; charset=utf-8",
        "",
    ]),
    hostile_text,
)  # fmt: skip
raw_bodies = st.one_of(
    st.binary(max_size=300), hostile_text.map(lambda t: t.encode("utf-8", "surrogatepass"))
)
ranges = st.one_of(
    st.none(),
    st.builds(
        lambda a, b: f"bytes={a}-{b}",
        st.one_of(st.integers(-5, 10**20).map(str), st.just(""), hostile_text),
        st.one_of(st.integers(-5, 10**20).map(str), st.just(""), hostile_text),
    ),
    hostile_text.map(lambda t: "bytes=" + t),
    hostile_text,
)
query_strings = st.dictionaries(
    st.sampled_from(["PROLIFIC_PID", "STUDY_ID", "SESSION_ID", "x"]), hostile_text, max_size=4
)
# Mostly the page on show (1) and real letters and kinds, so that most requests reach the views'
# own checks rather than stopping at a 404.
positions = mostly(st.just(1), st.one_of(st.integers(0, 12), st.integers(0, 10**30))).map(str)
letters = st.one_of(
    st.sampled_from(["A", "B", "C", "D"]), st.sampled_from(["Z", "a"]), hostile_text
)
kinds = st.one_of(
    st.sampled_from(["mp4", "webm", "png"]), st.sampled_from(["wav", "MP4", ""]), hostile_text
)


def segment(text: str) -> str:
    """A path segment as a browser would send it: percent-encoded, never empty, never a slash."""
    return quote(text, safe="") or "x"


@st.composite
def requests(draw, known):
    """``(method, path, kwargs)`` for the test client: one hostile request at one endpoint."""
    code = draw(mostly(st.sampled_from(known["codes"]), hostile_text.map(segment)))
    p_code = draw(mostly(st.just(known["participant"]), hostile_text.map(segment)))
    endpoint = draw(st.sampled_from(["entry", "start", "page", "clip", "answer", "media"]))
    if endpoint == "media":
        token = draw(mostly(st.sampled_from(known["tokens"]), hostile_text.map(segment)))
        path = f"/m/{token}.{segment(draw(kinds))}"
        method = draw(st.sampled_from(["get", "head", "post"]))
        headers = {}
        if (header := draw(ranges)) is not None:
            headers["HTTP_RANGE"] = header
        return method, path, headers
    path = {
        "entry": f"/s/{code}/",
        "start": f"/p/{p_code}/start/",
        "page": f"/p/{p_code}/page/{draw(positions)}/",
        "clip": f"/p/{p_code}/page/{draw(positions)}/clips/{segment(draw(letters))}/",
        "answer": f"/p/{p_code}/page/{draw(positions)}/answer/",
    }[endpoint]
    query = draw(query_strings)
    if query:
        path += "?" + urlencode(query)
    pairs = draw(form_pairs)
    how = draw(st.sampled_from(["urlencoded", "urlencoded", "raw"]))
    if how == "urlencoded":
        body = urlencode(pairs).encode()
        content_type = draw(st.one_of(st.just("application/x-www-form-urlencoded"), content_types))
    else:
        body, content_type = draw(raw_bodies), draw(content_types)
    method = draw(st.sampled_from(["post"] * 6 + ["get", "put"]))
    if method == "get":
        return method, path, {}
    return method, path, {"data": body, "content_type": content_type}


def counts():
    return Response.objects.count(), Rating.objects.count()


@pytest.fixture
def known(experiment, participant):
    """The real codes and tokens, so that some requests reach the views' own checks; page 1 is
    on show, so that clip reports for it are taken."""
    assert Client().get(participant.get_absolute_url()).status_code == 200
    return {
        "codes": [experiment.code],
        "participant": participant.code,
        "tokens": list(Stimulus.objects.values_list("token", flat=True)[:4]),
    }


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_hostile_requests_answer_below_500_and_store_nothing(known):
    before = counts()

    @settings(
        max_examples=600,
        deadline=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
        database=None,  # no .hypothesis folder in the repository
    )
    @given(request=requests(known))
    def check(request):
        method, path, kwargs = request
        # generic() sends the body's bytes as they are (post() would re-encode them).
        # A fresh browser each time: a session that remembers a participant would turn every
        # consent post into a redirect.
        fuzz_client = Client(raise_request_exception=False)
        response = fuzz_client.generic(method.upper(), path, **kwargs)
        assert response.status_code < 500, (method, path, kwargs, response.status_code)
        assert counts() == before, (method, path, kwargs)

    check()


@pytest.mark.parametrize(
    ("path", "headers"),
    [
        ("/s/{code}/?PROLIFIC_PID=%00&SESSION_ID=S1", {}),
        ("/s/{code}%00/", {}),
        ("/p/x%00/start/", {}),
        ("/s/{code}/", {"HTTP_USER_AGENT": "Mozilla\x00"}),
    ],
)
def test_a_nul_byte_in_the_address_or_a_header_is_400(experiment, path, headers, caplog):
    # Found by the fuzz above on PostgreSQL, whose text cannot hold NUL: it answered 500.
    response = Client(raise_request_exception=False).post(
        path.format(code=experiment.code), {"consent": "on"}, **headers
    )
    assert response.status_code == 400
    assert counts() == (0, 0) and not experiment.participants.exists()
    assert any("status=400" in r.getMessage() for r in caplog.records)
