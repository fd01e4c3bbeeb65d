// The experiment page's Copy buttons: each copies the text field its data-copy names.
"use strict";
document.addEventListener("click", async (event) => {
  const button = event.target.closest("button[data-copy]");
  if (!button) return;
  const field = document.getElementById(button.dataset.copy);
  const status = document.getElementById("copy-status");
  try {
    await navigator.clipboard.writeText(field.value);
    status.textContent = "Copied: " + field.value;
  } catch (error) {
    // No clipboard access (an insecure origin, a refused permission): select it to copy by hand.
    field.select();
    status.textContent = "Select the text and copy it (Ctrl+C): the browser refused the clipboard.";
  }
});
