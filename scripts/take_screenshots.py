"""Screenshots of a survey page for the docs: ``docs/survey_desktop.png`` and ``survey_phone.png``.

Usage: ``python -m scripts.take_screenshots BASE_URL ENTRY_PATH --out docs/``, e.g.
``python -m scripts.take_screenshots http://127.0.0.1:8000 /s/<experiment code>/ --out docs/``.
Each screenshot enrols a fresh participant (consent, instructions) and shows the first phrase page.
"""

import argparse
import sys
from pathlib import Path

CHROMIUM_PATH = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"]
SIZES = {
    "survey_desktop.png": {"viewport": {"width": 1280, "height": 900}, "device_scale_factor": 1},
    "survey_phone.png": {
        "viewport": {"width": 390, "height": 844},
        "device_scale_factor": 2,
        "is_mobile": True,
        "has_touch": True,
    },
}


def take_screenshots(base_url: str, entry_path: str, out_dir: Path, chromium: str) -> list[Path]:
    """Save one screenshot per size in ``out_dir``; returns their paths."""
    from playwright.sync_api import sync_playwright

    out_dir.mkdir(parents=True, exist_ok=True)
    saved = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        for name, options in SIZES.items():
            context = browser.new_context(**options)
            page = context.new_page()
            page.goto(base_url.rstrip("/") + entry_path)
            page.get_by_label("I have read the information above").check()
            page.get_by_role("button", name="Agree and continue").click()
            page.get_by_role("button", name="Start").click()
            page.locator("#progress").wait_for()
            page.wait_for_load_state("networkidle")
            path = out_dir / name
            page.screenshot(path=str(path), full_page=True)
            saved.append(path)
            context.close()
        browser.close()
    return saved


def cli(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base_url", help="where the survey is served, e.g. http://127.0.0.1:8000")
    parser.add_argument("entry_path", help="the participant link path, e.g. /s/<code>/")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="folder for the PNGs")
    parser.add_argument("--chromium", default=CHROMIUM_PATH, help="the Chromium executable")
    args = parser.parse_args(argv)
    if not args.base_url.startswith(("http://", "https://")):
        parser.error(f"BASE_URL must start with http:// or https://, got {args.base_url!r}")
    if not args.entry_path.startswith("/"):
        parser.error(f"ENTRY_PATH must start with '/', got {args.entry_path!r}")
    for path in take_screenshots(args.base_url, args.entry_path, args.out, args.chromium):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
