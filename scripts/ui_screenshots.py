"""Screenshots of the MLflow UI over the project's store, for docs/img/ (rerunnable).

Starts the server of ``make ui`` on a free port (or uses ``--url``), opens the registered
models page (names, latest versions, aliases) and a run comparison of the one-demo
fine-tuning runs of every task (their ``<agent>.success_rate`` side by side) in headless
Chromium (Debian's ``chromium``, driven by Playwright's Python package with
``executable_path``), and writes PNGs:

    .venv/bin/pip install playwright      # the driver only; the browser is Debian's chromium
    .venv/bin/python scripts/ui_screenshots.py [--store mlruns] [--out docs/img]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import urllib.parse
import urllib.request
from pathlib import Path

from lit_switch.registry.ui import free_port, server_command, start, stop

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


def api(url: str, path: str, body: dict) -> dict:
    req = urllib.request.Request(f"{url}/api/2.0/mlflow/{path}", data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    return json.load(urllib.request.urlopen(req, timeout=30))


def comparison_url(url: str) -> str | None:
    """The compare page of the finished one-demo fine-tuning runs, newest per task."""
    q = urllib.parse.urlencode({"experiment_name": "lit-switch-finetune"})
    exp = json.load(urllib.request.urlopen(f"{url}/api/2.0/mlflow/experiments/get-by-name?{q}", timeout=30))
    eid = exp["experiment"]["experiment_id"]
    runs = api(url, "runs/search", {"experiment_ids": [eid], "max_results": 200,
                                    "filter": "tags.demos = '1' and tags.agents LIKE '%switch_%' and attributes.status = 'FINISHED'",
                                    "order_by": ["attributes.start_time DESC"]}).get("runs", [])
    newest: dict[str, str] = {}
    for r in runs:
        tags = {t["key"]: t["value"] for t in r["data"].get("tags", [])}
        newest.setdefault(tags.get("task", "?"), r["info"]["run_id"])
    if not newest:
        return None
    ids = json.dumps(list(newest.values()))
    return f"{url}/#/compare-runs?runs={urllib.parse.quote(ids)}&experiments={urllib.parse.quote(json.dumps([eid]))}"


def tidy(page) -> None:
    """Close the one-time announcement dialog and the assistant side panel, if shown."""
    page.keyboard.press("Escape")
    for name in ("Close", "close"):
        for b in page.get_by_role("button", name=name).all():
            try:
                b.click(timeout=1000)
            except Exception:
                pass
    page.wait_for_timeout(500)


def shoot(url: str, out: Path) -> list[Path]:
    from playwright.sync_api import sync_playwright

    shots = [("ui-models.png", f"{url}/#/models")]
    cmp = comparison_url(url)
    if cmp:
        shots.append(("ui-compare-finetune.png", cmp))
    made = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 900})
        for name, link in shots:
            page.goto(link)
            page.wait_for_timeout(6000)
            tidy(page)
            full = "compare" in name
            if full:  # the metrics table is below the plots, run details and params: fold those away
                for section in ("Visualizations", "Run details", "Parameters"):
                    try:
                        page.get_by_text(section, exact=True).first.click(timeout=2000)
                        page.wait_for_timeout(500)
                    except Exception:
                        pass
            page.screenshot(path=str(out / name), full_page=full)
            made.append(out / name)
            print(f"wrote {out / name} ({link})")
        browser.close()
    return made


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", type=Path, default=Path("mlruns"))
    ap.add_argument("--out", type=Path, default=Path("docs/img"))
    ap.add_argument("--url", default=None, help="a running MLflow UI instead of starting one")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    if a.url:
        shoot(a.url.rstrip("/"), a.out)
        return 0
    proc, url = start(server_command(a.store, free_port()), Path(tempfile.mkdtemp()) / "ui.log")
    try:
        shoot(url, a.out)
    finally:
        stop(proc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
