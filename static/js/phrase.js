// One phrase page. Each clip reports to the server (its section's data-report-url) when a play
// starts from the beginning and when it ends, with the browser's own measurements, and every
// value set on its slider. The server decides at Submit what counts (evaluation/models/viewing.py,
// docs/viewing.md); the page only makes sure its account arrives:
// - every report carries the page's sequence number, so order never depends on the network;
// - reports wait in an outbox (kept in sessionStorage too, so a reload resends them) and are
//   retried with backoff until the server answers, sooner when the browser comes back online;
// - Submit waits until the outbox is empty, and says so when the connection is down.
// One clip plays at a time. A slider is enabled once its clip has played to its end, and holds a
// rating once it is moved or its Keep button is pressed; Submit is enabled once every clip has
// both. A single-stimulus page has five categories (radio buttons) where MUSHRA has a slider, and
// reports the one chosen as a slider value. A page of two clips has no control per clip but one
// question about the pair, enabled once both clips have played to their end; each answer chosen
// is reported too (the fieldset's data-report-url), so that a reload shows it chosen. One live
// region speaks each change.
"use strict";

(function () {
  const form = document.getElementById("rating-form");
  if (!form) return;
  // The design's words for a clip's answer ("rated", "Rating"; a ranking page's "ranked", "Rank").
  const words = {
    answered: form.dataset.answeredWord || "rated",
    prompt: form.dataset.answerPrompt || "Rate each one to enable Submit.",
    value: form.dataset.valueWord || "Rating",
  };
  const csrfToken = form.elements.csrfmiddlewaretoken.value;
  const announcer = document.getElementById("announcer");
  const submit = document.getElementById("submit");
  const submitHint = document.getElementById("submit-hint");
  const clips = Array.from(form.querySelectorAll(".clip"));
  const videos = clips.map((clip) => clip.querySelector("video"));
  // A page of two clips: its one question (absent on MUSHRA and single-stimulus pages).
  const answer = document.getElementById("answer");
  // Benchmarks and tests run the server's viewing clock faster; the clips then play that fast.
  const clockScale = parseFloat(form.dataset.clockScale || "1");
  const SLIDER_DELAY_MS = 300; // one report per pause in a drag or in a run of arrow presses
  const RETRY_MS = [250, 500, 1000, 2000, 4000]; // then every RETRY_MS's last, with jitter
  // A 4xx answer is final (the page moved on, the report makes no sense) except these.
  const RETRIED_STATUSES = [408, 425, 429];
  const storageKey = "headmotion-outbox:" + form.dataset.pageKey;

  // The outbox: reports not yet acknowledged, by sequence number.
  const kept = loadKept();
  let seq = Math.max(parseInt(form.dataset.seq, 10) || 0, kept.seq);
  const outbox = new Map(kept.reports.map((r) => [r.fields.seq, r]));
  // The clips this browser played to their end on this page: a reload shows them played even
  // when some of their reports reached the server and others wait (the server decides at Submit).
  const playedHere = new Set(Array.isArray(kept.played) ? kept.played : []);
  const sending = new Set();
  const retryTimers = new Map();
  let submitting = false;
  let connectionDown = false;

  function loadKept() {
    try {
      const value = JSON.parse(sessionStorage.getItem(storageKey));
      if (value && Array.isArray(value.reports)) return value;
    } catch (error) {
      // No storage (a private window may refuse it) or nothing readable: start empty.
    }
    return { seq: 0, reports: [] };
  }

  function keep() {
    try {
      const value = { seq, reports: Array.from(outbox.values()), played: Array.from(playedHere) };
      sessionStorage.setItem(storageKey, JSON.stringify(value));
    } catch (error) {
      // Storage full or refused: the page still sends and retries; only a reload would lose it.
    }
  }

  function clientMs() {
    // Monotonic within the page, and close to the wall clock across reloads.
    return performance.timeOrigin + performance.now();
  }

  function report(url, fields) {
    seq += 1;
    const entry = { url, fields: Object.assign({}, fields, { seq }) };
    outbox.set(seq, entry);
    keep();
    send(entry, 0);
    return seq;
  }

  function acknowledged(entry) {
    outbox.delete(entry.fields.seq);
    keep();
    if (outbox.size === 0) {
      connectionDown = false;
      if (submitting) sendForm();
    }
  }

  function send(entry, attempt) {
    const number = entry.fields.seq;
    if (!outbox.has(number) || sending.has(number)) return;
    clearTimeout(retryTimers.get(number));
    retryTimers.delete(number);
    sending.add(number);
    const body = new URLSearchParams(entry.fields);
    body.set("csrfmiddlewaretoken", csrfToken);
    fetch(entry.url, { method: "POST", body, credentials: "same-origin", keepalive: true })
      .then((response) => {
        sending.delete(number);
        if (response.ok || (response.status < 500 && !RETRIED_STATUSES.includes(response.status))) {
          acknowledged(entry);
        } else {
          retry(entry, attempt);
        }
      })
      .catch(() => {
        sending.delete(number);
        retry(entry, attempt);
      });
  }

  function retry(entry, attempt) {
    connectionDown = true;
    if (submitting) showWaiting();
    const base = RETRY_MS[Math.min(attempt, RETRY_MS.length - 1)];
    const delay = base * (0.75 + Math.random() / 2);
    retryTimers.set(entry.fields.seq, setTimeout(() => send(entry, attempt + 1), delay));
  }

  function resendAll() {
    outbox.forEach((entry) => send(entry, 0));
  }

  window.addEventListener("online", resendAll);

  function announce(text) {
    announcer.textContent = text;
  }

  function updateSubmit() {
    if (submitting) return;
    const played = clips.every((clip) => clip.classList.contains("played"));
    const rated = answer
      ? answer.querySelector("input:checked") !== null
      : clips.every((clip) => !clip.classList.contains("unrated"));
    submit.disabled = !(played && rated);
    if (answer) {
      answer.disabled = !played;
      submitHint.textContent = !played
        ? "Submit becomes available once both clips have been played to their end and you have answered."
        : !rated
          ? "Both clips have been played. Answer the question to enable Submit."
          : "Both clips have been played and you have answered. Press Submit to go on.";
    } else if (!played) {
      submitHint.textContent = "Submit becomes available once every clip has been played to its end and " + words.answered + ".";
    } else if (!rated) {
      submitHint.textContent = "Every clip has been played. " + words.prompt;
    } else {
      submitHint.textContent = "Every clip has been played and " + words.answered + ". Press Submit to go on.";
    }
  }

  function showWaiting() {
    const text = connectionDown || !navigator.onLine
      ? "Your connection seems to be down. Your answers are kept in this page and will be sent " +
        "when it is back; the page then goes on by itself."
      : "Sending your answers to the server.";
    if (submitHint.textContent !== text) {
      submitHint.textContent = text;
      announce(text);
    }
  }

  function sendForm() {
    if (outbox.size > 0) {
      showWaiting();
      return;
    }
    try {
      sessionStorage.removeItem(storageKey);
    } catch (error) {
      // Nothing kept to remove.
    }
    // form.submit is the button whose id is "submit"; the form's own method is called instead.
    HTMLFormElement.prototype.submit.call(form);
  }

  function setUp(clip) {
    const letter = clip.dataset.letter;
    const url = clip.dataset.reportUrl;
    const video = clip.querySelector("video");
    const play = clip.querySelector("button.play");
    const retryButton = clip.querySelector("button.retry");
    const keepButton = clip.querySelector("button.keep");
    // The clip's rating control: a 0-100 slider, five categories, or none (a pair page).
    const range = clip.querySelector('input[type="range"]');
    const categories = Array.from(clip.querySelectorAll('input[type="radio"]'));
    const slider = range || (categories.length ? categoryControl(categories) : null);
    const ratingLabel = () => (range ? range.value : slider.label());
    const sliderSeq = form.elements["seq_" + letter];
    const output = clip.querySelector("output");
    const status = clip.querySelector(".clip-status");
    const sources = video.querySelectorAll("source");
    const waiting = Array.from(outbox.values()).filter((entry) => entry.url === url);
    // The last play the server or the outbox knows of.
    let playNumber = Math.max(parseInt(clip.dataset.plays, 10) || 0, ...waiting.map((e) => e.fields.play || 0));
    let fromStart = true; // the next playback starts a new play from the beginning
    let sliderTimer = null;
    video.defaultPlaybackRate = clockScale;
    video.playbackRate = clockScale;

    function show(text, spoken) {
      status.textContent = text;
      if (spoken) announce(text);
    }

    function failed() {
      show("Clip " + letter + " could not be loaded. Check your connection and load it again.", true);
      play.textContent = "Play clip " + letter;
      retryButton.hidden = false;
    }

    function sendSlider() {
      if (!slider) return;
      clearTimeout(sliderTimer);
      sliderTimer = null;
      sliderSeq.value = report(url, { event: "slider", value: slider.value });
    }

    function rated() {
      clip.classList.remove("unrated");
      output.textContent = words.value + ": " + ratingLabel();
      slider.setAttribute("aria-valuetext", ratingLabel());
      if (keepButton && keepButton === document.activeElement) slider.focus();
      if (keepButton) keepButton.hidden = true;
      updateSubmit();
    }

    function playedToEnd() {
      clip.classList.add("played");
      if (slider) slider.disabled = false;
      if (keepButton) keepButton.hidden = !clip.classList.contains("unrated");
      play.textContent = "Replay clip " + letter;
      updateSubmit();
    }

    function coveredSeconds() {
      // Seconds of the clip inside the element's played ranges (normalised: none overlap).
      let total = 0;
      for (let i = 0; i < video.played.length; i += 1) {
        total += Math.min(video.played.end(i), video.duration) - Math.max(video.played.start(i), 0);
      }
      return total;
    }

    // What this browser did before a reload shows as the participant left it.
    if (playedHere.has(letter) || waiting.some((entry) => entry.fields.event === "end")) {
      playedToEnd();
    }
    const lastSlider = waiting.filter((e) => e.fields.event === "slider").pop();
    if (slider && lastSlider && lastSlider.fields.seq > (parseInt(clip.dataset.sliderSeq, 10) || 0)) {
      slider.value = lastSlider.fields.value;
      sliderSeq.value = lastSlider.fields.seq;
      rated();
    }

    play.addEventListener("click", () => {
      if (!video.paused) {
        video.pause();
        return;
      }
      if (video.ended) video.currentTime = 0;
      video.playbackRate = clockScale;
      video.play().catch((error) => {
        if (error.name !== "AbortError") failed(); // AbortError: paused before it started
      });
    });
    video.addEventListener("play", () => {
      videos.forEach((other) => other !== video && other.pause());
      play.textContent = "Pause clip " + letter;
      show("Clip " + letter + " is playing.", true);
    });
    video.addEventListener("playing", () => {
      // Counted once playback has begun; the time is when it began, from the element's own
      // position, however late this event comes on a slow device.
      if (!fromStart) return;
      fromStart = false;
      playNumber += 1;
      const began = clientMs() - (video.currentTime * 1000) / video.playbackRate;
      report(url, { event: "start", play: playNumber, client_ms: began.toFixed(1) });
    });
    video.addEventListener("pause", () => {
      if (video.ended) return;
      play.textContent = "Play clip " + letter;
      show("Clip " + letter + " is paused.", false); // paused by the page or by the participant
    });
    video.addEventListener("ended", () => {
      playedHere.add(letter); // kept with the end's report, below
      report(url, {
        event: "end",
        play: playNumber,
        client_ms: clientMs().toFixed(1),
        covered_s: coveredSeconds().toFixed(3),
      });
      fromStart = true;
      playedToEnd();
      const enabled = answer ? "" : range ? "; its slider is enabled" : "; its " + words.value.toLowerCase() + " is enabled";
      show("Clip " + letter + " has been played to its end" + enabled + ".", true);
    });
    video.addEventListener("error", failed);
    if (sources.length) sources[sources.length - 1].addEventListener("error", failed);
    // Every source may have failed before this script ran (its error events are then missed):
    // the element then waits with no source and no data. Checked a moment later, because the
    // same state also stands briefly before it first picks a source.
    setTimeout(() => {
      if (video.networkState === HTMLMediaElement.NETWORK_NO_SOURCE && video.readyState === 0) {
        failed();
      }
    }, 1000);
    retryButton.addEventListener("click", () => {
      play.focus();
      retryButton.hidden = true;
      show("Loading clip " + letter + " again.", true);
      fromStart = true;
      video.load();
      video.addEventListener("loadeddata", () => show("Clip " + letter + " is ready to play.", true), {
        once: true,
      });
    });
    if (range) {
      range.addEventListener("input", () => {
        rated();
        clearTimeout(sliderTimer);
        sliderTimer = setTimeout(sendSlider, SLIDER_DELAY_MS);
      });
      range.addEventListener("pointerup", () => {
        // A click on the slider where it already stands changes no value but is a rating too.
        if (range.disabled || !clip.classList.contains("unrated")) return;
        rated();
        sendSlider();
      });
      keepButton.addEventListener("click", () => {
        rated();
        sendSlider();
      });
    } else if (slider) {
      categories.forEach((radio) =>
        radio.addEventListener("change", () => {
          rated();
          sendSlider(); // one choice is one report: no drag to wait out
        }),
      );
    }
    return () => {
      if (sliderTimer !== null) sendSlider();
    };
  }

  // Five categories seen through a slider's eyes: value, disabled, label, focus.
  function categoryControl(radios) {
    const checked = () => radios.find((radio) => radio.checked);
    return {
      get value() {
        const radio = checked();
        return radio ? radio.value : "";
      },
      set value(value) {
        radios.forEach((radio) => (radio.checked = radio.value === String(value)));
      },
      set disabled(off) {
        radios.forEach((radio) => (radio.disabled = off));
      },
      label() {
        const radio = checked();
        return radio ? radio.parentElement.textContent.trim() : "";
      },
      setAttribute() {}, // a radio group speaks its own checked label
      focus() {
        (checked() || radios[0]).focus();
      },
    };
  }

  if (answer) setUpAnswer();

  // A pair page's answer: reported at each choice, in the page's one sequence of reports; after
  // a reload, an answer still waiting in the outbox and newer than the server's shows chosen.
  function setUpAnswer() {
    const url = answer.dataset.reportUrl;
    const waiting = Array.from(outbox.values()).filter((entry) => entry.url === url).pop();
    if (waiting && waiting.fields.seq > (parseInt(answer.dataset.answerSeq, 10) || 0)) {
      answer.querySelectorAll("input").forEach((radio) => {
        radio.checked = radio.value === String(waiting.fields.answer);
      });
    }
    answer.addEventListener("change", (event) => {
      report(url, { answer: event.target.value });
      updateSubmit();
    });
  }

  const flushes = clips.map(setUp);
  updateSubmit();
  resendAll(); // what a reload found in the outbox
  // Leaving the page (a reload, a link) within a slider's pause: its value goes to the outbox,
  // so the next page load shows and resends it.
  window.addEventListener("pagehide", () => flushes.forEach((flush) => flush()));

  form.addEventListener("submit", (event) => {
    // The server takes each score with its report's sequence number: number those still
    // waiting for the slider's pause, then go on once the outbox is empty.
    event.preventDefault();
    if (submitting || submit.disabled) return;
    flushes.forEach((flush) => flush());
    submitting = true;
    submit.disabled = true; // a second click would only be refused by the server
    sendForm();
  });
})();
