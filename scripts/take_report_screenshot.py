"""A screenshot of an experiment's results report for the docs: ``docs/report.png``.

Usage: ``python -m scripts.take_report_screenshot BASE_URL SLUG --user admin --password-file
var/demo/admin-password.txt --out docs/report.png``, against a server where the experiment has
ratings (on the demo: ``DEMO_SIMULATED=20 make demo``). It logs in through the admin's login
page and saves the top of the report page (``--height`` pixels of it).
"""

import argparse
import sys
from pathlib import Path

CHROMIUM_PATH = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"]


def take_report_screenshot(
    base_url: str, slug: str, user: str, password: str, out: Path, height: int, chromium: str
) -> Path:
    from playwright.sync_api import sync_playwright

    base_url = base_url.rstrip("/")
    out.parent.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        page = browser.new_context(viewport={"width": 1400, "height": height}).new_page()
        page.goto(f"{base_url}/admin/login/?next=/admin/")
        page.get_by_label("Username").fill(user)
        page.get_by_label("Password").fill(password)
        page.get_by_role("button", name="Log in").click()
        page.wait_for_url(f"{base_url}/admin/")
        page.goto(f"{base_url}/staff/experiments/{slug}/report/?simulated=1")  # the demo's data
        page.locator("#figures svg").first.wait_for()
        page.screenshot(path=str(out), full_page=False)
        browser.close()
    return out


def cli(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base_url", help="where the survey is served, e.g. http://127.0.0.1:8000")
    parser.add_argument("slug", help="the experiment's slug")
    parser.add_argument("--user", default="admin", help="a staff user (default admin)")
    parser.add_argument(
        "--password-file", type=Path, required=True, help="a file holding the user's password"
    )
    parser.add_argument("--out", type=Path, default=Path("docs/report.png"), help="the PNG")
    parser.add_argument("--height", type=int, default=2400, help="pixels of the page to keep")
    parser.add_argument("--chromium", default=CHROMIUM_PATH, help="the Chromium executable")
    args = parser.parse_args(argv)
    if not args.base_url.startswith(("http://", "https://")):
        parser.error(f"BASE_URL must start with http:// or https://, got {args.base_url!r}")
    password = args.password_file.read_text().strip()
    print(
        take_report_screenshot(
            args.base_url, args.slug, args.user, password, args.out, args.height, args.chromium
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli())
