// One phrase page: a clip's slider is enabled only once that clip has played to its end;
// Submit is enabled once every slider is. Play counts and seconds played go in hidden fields.
"use strict";

(function () {
  const form = document.getElementById("rating-form");
  if (!form) return;
  const status = document.getElementById("status");
  const submit = document.getElementById("submit");
  const clips = Array.from(form.querySelectorAll(".clip"));

  function announce(text) {
    status.textContent = text;
  }

  function updateSubmit() {
    const ready = clips.every((clip) => !clip.querySelector('input[type="range"]').disabled);
    submit.disabled = !ready;
    if (ready) announce("Every clip has been played. You can rate them and press Submit.");
  }

  clips.forEach((clip) => {
    const letter = clip.dataset.letter;
    const video = clip.querySelector("video");
    const button = clip.querySelector("button.play");
    const slider = clip.querySelector('input[type="range"]');
    const output = clip.querySelector("output");
    const plays = document.getElementById("plays-" + letter);
    const seconds = document.getElementById("seconds-" + letter);
    const ended = document.getElementById("ended-" + letter);
    let playedFrom = null;

    function addPlayedTime() {
      if (playedFrom === null) return;
      const delta = Math.max(0, video.currentTime - playedFrom);
      seconds.value = (parseFloat(seconds.value) + delta).toFixed(3);
      playedFrom = null;
    }

    button.addEventListener("click", () => {
      if (!video.paused && !video.ended) {
        video.pause();
        return;
      }
      if (video.ended || video.currentTime >= video.duration) video.currentTime = 0;
      video.play().catch(() => announce("Clip " + letter + " could not be played."));
    });
    video.addEventListener("play", () => {
      if (video.currentTime < 0.05) plays.value = String(parseInt(plays.value, 10) + 1);
      playedFrom = video.currentTime;
      button.textContent = "Pause clip " + letter;
      announce("Clip " + letter + " is playing.");
    });
    video.addEventListener("pause", () => {
      addPlayedTime();
      if (!video.ended) button.textContent = "Play clip " + letter;
    });
    video.addEventListener("ended", () => {
      addPlayedTime();
      ended.value = "1";
      slider.disabled = false;
      clip.classList.add("played");
      button.textContent = "Replay clip " + letter;
      clip.querySelector(".hint").textContent = "Played to the end: the slider is enabled.";
      announce("Clip " + letter + " finished; its rating slider is now enabled.");
      updateSubmit();
    });
    slider.addEventListener("input", () => {
      output.textContent = "Value: " + slider.value;
    });
  });

  form.addEventListener("submit", () => {
    // A second click while the first submit is on its way would only be refused by the server.
    submit.disabled = true;
  });
})();
