"""The study report in a real browser (Debian's chromium, driven by Playwright)."""

from __future__ import annotations

from pathlib import Path

from study_helpers import small_study

import hexdesign
from hexdesign.studies import parse_study
from hexdesign.studies.report import write_study_report


def test_the_report_renders_its_figures_and_runs_no_script(
    tmp_path: Path, inline_table, browser
) -> None:
    study = parse_study(small_study(name="<img src=x onerror=alert(1)> study"))
    write_study_report(inline_table, study, tmp_path)
    # the session's browser (tests/conftest.py): skipped with the reason if none
    page = browser.new_page()
    dialogs: list[str] = []
    page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto((tmp_path / "report.html").as_uri())
    assert page.title() == "hexdesign study: <img src=x onerror=alert(1)> study"
    widths = page.eval_on_selector_all("figure img", "imgs => imgs.map(i => i.naturalWidth)")
    assert len(widths) == 2 and all(w > 100 for w in widths)  # both heat maps decoded
    assert page.locator("#status tr").count() == 1 + 3  # header + ok, empty, failed
    assert page.locator("#best tr").count() == 1 + 7  # the 7 variants with a design
    assert page.locator("#failures tr").count() == 1 + 3
    heading = page.locator("h1").inner_text()
    page.close()
    assert "<img src=x onerror=alert(1)>" in heading  # shown as text
    assert dialogs == []  # nothing in the user's text ran
    assert all(u.startswith(("file:", "data:")) for u in requests)  # no network
    assert hexdesign.__version__
