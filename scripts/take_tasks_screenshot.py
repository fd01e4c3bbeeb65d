"""A screenshot of an experiment's clip tasks for the docs: ``docs/tasks.png``.

Usage: ``python -m scripts.take_tasks_screenshot BASE_URL SLUG --password PW --out docs/``
against a running ``make demo`` (user ``admin``; its password is in var/demo/admin-password.txt).
It submits two phrases as text, so that the list shows tasks queued and rendering beside the
study's finished ones, and saves the page once two of them are rendering.
"""

import argparse
import sys
from pathlib import Path

from scripts.take_screenshots import CHROMIUM_ARGS, CHROMIUM_PATH


def take(base_url: str, slug: str, password: str, out: Path, chromium: str) -> Path:
    from playwright.sync_api import sync_playwright

    out.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(f"{base_url.rstrip('/')}/admin/login/")
        page.get_by_label("Username").fill("admin")
        page.get_by_label("Password").fill(password)
        page.get_by_role("button", name="Log in").click()
        page.goto(f"{base_url.rstrip('/')}/admin/evaluation/experiment/?q={slug}")
        page.locator("#result_list tbody th a").first.click()
        page.get_by_role("link", name="Make clips from text or motion files").click()
        page.get_by_label("Phrases").fill("Yes, I think that works.\nNo, not on a Sunday.")
        page.get_by_label("make the other conditions' clips anyway").check()  # ground_truth
        page.get_by_role("button", name="Make clips from text").click()
        for _ in range(60):  # until both workers render (they start in seconds, or minutes)
            if page.locator('tr[data-status="running"]').count() >= 2:
                break
            page.wait_for_timeout(1500)
            page.reload()
        path = out / "tasks.png"
        page.screenshot(path=str(path))
        browser.close()
    return path


def cli(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base_url", help="where the app is served, e.g. http://127.0.0.1:8000")
    parser.add_argument("slug", help="the experiment's slug, e.g. head-motion-2017")
    parser.add_argument("--password", required=True, help="the admin account's password")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="folder for the PNG")
    parser.add_argument("--chromium", default=CHROMIUM_PATH, help="the Chromium executable")
    args = parser.parse_args(argv)
    print(take(args.base_url, args.slug, args.password, args.out, args.chromium))
    return 0


if __name__ == "__main__":
    sys.exit(cli())
