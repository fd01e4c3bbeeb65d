"""A screenshot of an experiment's upload page after a refused ZIP, for the docs: ``docs/upload.png``.

Usage: ``python -m scripts.take_upload_screenshot BASE_URL EXPERIMENT_ID ZIP --user U --password P
--out docs/upload.png``. It logs in to the admin as ``U``, uploads ``ZIP`` on the experiment's
upload page and saves the page as it answers (its list of problems when the ZIP is refused).
"""

import argparse
import sys
from pathlib import Path

from scripts.take_screenshots import CHROMIUM_ARGS, CHROMIUM_PATH


def take_upload_screenshot(
    base_url: str, experiment_id: int, archive: Path, user: str, password: str, out: Path,
    chromium: str,
) -> Path:  # fmt: skip
    from playwright.sync_api import sync_playwright

    base_url = base_url.rstrip("/")
    out.parent.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(f"{base_url}/admin/login/?next=/admin/")
        page.get_by_label("Username").fill(user)
        page.get_by_label("Password").fill(password)
        page.get_by_role("button", name="Log in").click()
        page.goto(f"{base_url}/admin/evaluation/experiment/{experiment_id}/upload/")
        page.get_by_label("ZIP of clips").set_input_files(archive)
        page.get_by_role("button", name="Upload the ZIP").click()
        page.wait_for_load_state("networkidle")
        page.screenshot(path=str(out), full_page=True)
        browser.close()
    return out


def cli(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base_url", help="where the admin is served, e.g. http://127.0.0.1:8000")
    parser.add_argument("experiment_id", type=int, help="the experiment's id (in its admin URL)")
    parser.add_argument("zip", type=Path, help="the ZIP to upload")
    parser.add_argument("--user", required=True, help="an admin account's username")
    parser.add_argument("--password", required=True, help="its password")
    parser.add_argument("--out", type=Path, default=Path("docs/upload.png"), help="the PNG")
    parser.add_argument("--chromium", default=CHROMIUM_PATH, help="the Chromium executable")
    args = parser.parse_args(argv)
    if not args.base_url.startswith(("http://", "https://")):
        parser.error(f"BASE_URL must start with http:// or https://, got {args.base_url!r}")
    if not args.zip.is_file():
        parser.error(f"no such ZIP: {args.zip}")
    path = take_upload_screenshot(
        args.base_url, args.experiment_id, args.zip, args.user, args.password, args.out,
        args.chromium,
    )  # fmt: skip
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
