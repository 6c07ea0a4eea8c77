"""The explorer in a real browser: Debian's chromium driven by Playwright, a real server.

Skipped, with the reason, where chromium or Playwright is missing (``.ci/run`` installs
chromium, so CI runs them).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("starlette", reason="the explorer needs: pip install 'hexdesign[explore]'")

import hexdesign

WAIT_DRAWN = "g => window.__explore.drawn.gen >= g"
WAIT_DETAILS = "g => window.__explore.detailsDrawn.gen >= g"

DEMO = hexdesign.example_problem("demo")
RHO_MIN = DEMO.legs[2].rho_min
RHO_MAX = DEMO.legs[2].rho_max


def _js(x: float) -> str:
    """A number as the page writes it in a field (JavaScript's String(x))."""
    return f"{x:g}" if x != int(x) else str(int(x))


def _outside(problem: hexdesign.Problem) -> tuple[float, float]:
    """A design right of the whole robot's region (so invalid), at a tenth of its height."""
    bounds = hexdesign.allowable_region(problem).bounds
    assert bounds is not None
    return 1.05 * bounds[2], bounds[1] + 0.1 * (bounds[3] - bounds[1])


def _problem(page: Any) -> dict[str, Any]:
    data: dict[str, Any] = page.evaluate("() => window.__explore.S.problem")
    return data


def _set_slider(page: Any, selector: str, value: float) -> int:
    """Move a range input as a user does (value, then an input event); the edit's generation."""
    gen: int = page.evaluate(
        """([sel, v]) => {
            const s = document.querySelector(sel);
            s.value = String(v);
            s.dispatchEvent(new Event('input', {bubbles: true}));
            return window.__explore.S.gen;
        }""",
        [selector, value],
    )
    return gen


def _click_design(page: Any, R1: float, r1: float) -> dict[str, Any]:
    """Click the plane where the design (R1, r1) is drawn; the design the page checked."""
    x, y = page.evaluate(
        """([R1, r1]) => {
            const box = document.getElementById('plane').getBoundingClientRect();
            const v = window.__explore.S.view;
            return [box.left + v.tx + v.k * R1, box.top + v.ty - v.k * r1];
        }""",
        [R1, r1],
    )
    before = page.evaluate("() => window.__explore.checked")
    page.mouse.click(x, y)
    page.wait_for_function("n => window.__explore.checked > n", arg=before)
    check: dict[str, Any] = page.evaluate("() => window.__explore.S.check")
    return check


def test_stroke_slider_redraws_the_exact_region(page: Any) -> None:
    stroke = round(0.97 * RHO_MAX, 1)  # shorter strokes (on the slider's 0.1 steps)
    gen = _set_slider(page, "#all-rho_max", stroke)
    page.wait_for_function(WAIT_DRAWN, arg=gen)
    problem = _problem(page)
    assert {leg["rho_max"] for leg in problem["legs"]} == {stroke}
    expected = hexdesign.allowable_region(hexdesign.parse_problem(problem)).area
    demo = hexdesign.allowable_region(hexdesign.example_problem("demo")).area
    shown = page.locator("#area")
    assert float(shown.get_attribute("data-area")) == pytest.approx(expected, rel=1e-12)
    assert expected > 1.0 and abs(expected - demo) > 1.0  # the edit changed the region
    assert f"{expected:.6g}"[:5] in shown.inner_text()
    # The per-leg field follows the slider.
    assert page.locator('[data-path="legs[3].rho_max"]').input_value() == _js(stroke)
    # The drawn outline is the region: its path has the region's vertices.
    d = page.locator("#common").get_attribute("d")
    assert d.count("M") >= 1 and d.count("L") > 50
    # The axes say the problem's unit.
    unit = hexdesign.parse_problem(problem).units
    titles = page.evaluate(
        "() => [...document.querySelectorAll('#axes text.title')].map((t) => t.textContent)"
    )
    assert unit and titles == [
        f"R1, base radius ({unit})",
        f"r1, platform radius ({unit})",
    ]


def test_click_valid_and_invalid_designs(page: Any) -> None:
    demo = DEMO
    choice = hexdesign.best_design(demo)
    assert choice.R1 is not None and choice.r1 is not None and choice.buildable
    page.wait_for_function(WAIT_DETAILS, arg=1)
    # The page shows the buildable design best_design chooses, in the problem's unit.
    shown = page.evaluate("() => window.__explore.S.details.design")
    assert (shown["R1"], shown["r1"]) == (choice.R1, choice.r1) and shown["buildable"]
    assert f"R1 = {choice.R1:.5g} {demo.units}" in page.locator("#design-best").inner_text()
    valid = _click_design(page, choice.R1, choice.r1)
    verdict = hexdesign.check_design(demo, valid["R1"], valid["r1"])
    assert valid["valid"] is True and verdict.valid
    # Within a few pixels of the click (the plane is about 500 mm over 800 pixels).
    assert abs(valid["R1"] - choice.R1) < 2.0 and abs(valid["r1"] - choice.r1) < 2.0
    badge = page.locator("#verdict")
    assert badge.inner_text() == "VALID" and badge.get_attribute("data-valid") == "true"
    assert page.locator("#leg-margins tr").count() == 7  # a header and six legs
    invalid = _click_design(page, *_outside(demo))
    verdict = hexdesign.check_design(demo, invalid["R1"], invalid["r1"])
    assert invalid["valid"] is False and not verdict.valid
    assert badge.inner_text() == "INVALID"
    assert verdict.worst is not None
    assert page.locator("#verdict-worst").inner_text().startswith(verdict.worst.constraint)
    assert page.locator("#verdict-reasons li").first.inner_text() == verdict.reasons()[0]
    assert page.locator("td.neg").count() >= 1
    # The 3-D view plays along the trajectory: the pose moves.
    info = page.locator("#pose-info").inner_text()
    page.locator("#pose-play").click()
    page.wait_for_function("t => document.getElementById('pose-info').textContent !== t", arg=info)
    page.locator("#pose-play").click()


def test_export_yaml_loads_back(page: Any, tmp_path: Path, live_out: Path) -> None:
    rho_min = DEMO.legs[0].rho_min + 6.5
    page.locator('[data-path="legs[0].rho_min"]').fill(_js(rho_min))
    page.wait_for_function(WAIT_DRAWN, arg=page.evaluate("() => window.__explore.S.gen"))
    with page.expect_download() as info:
        page.locator("#export-yaml").click()
    saved = tmp_path / "problem.yaml"
    info.value.save_as(saved)
    edited = hexdesign.parse_problem(_problem(page))
    assert edited.legs[0].rho_min == rho_min
    back = hexdesign.load_problem(saved)
    assert hexdesign.problem_to_dict(back) == hexdesign.problem_to_dict(edited)
    assert (live_out / "problem.yaml").read_text(encoding="utf-8") == saved.read_text(
        encoding="utf-8"
    )
    page.wait_for_function(
        "() => document.getElementById('export-status').textContent.includes('problem.yaml')"
    )


def test_bad_number_gives_an_inline_error(page: Any) -> None:
    field = page.locator('[data-path="legs[2].rho_max"]')
    area_before = page.locator("#area").get_attribute("data-area")
    field.fill("4x5")
    note = page.locator('.field-error[data-for="legs[2].rho_max"]')
    note.wait_for()
    bad = copy.deepcopy(_problem(page))
    with pytest.raises(hexdesign.ProblemError) as expected:
        hexdesign.parse_problem(bad)
    assert note.inner_text() == expected.value.message
    # Next to the field, which is marked; the plane keeps the last valid region.
    assert field.evaluate("e => e.nextElementSibling.dataset.for") == "legs[2].rho_max"
    assert "input-invalid" in (field.get_attribute("class") or "")
    assert page.locator("#banner").is_visible()
    assert page.locator("#area").get_attribute("data-area") == area_before
    field.fill(_js(RHO_MAX))
    note.wait_for(state="detached")
    assert not page.locator("#banner").is_visible()
    # A value out of range: the library's message, at the field.
    field.fill(_js(RHO_MIN / 2))
    page.locator('.field-error[data-for="legs[2].rho_max"]').wait_for()
    assert "rho_max > rho_min" in page.locator(".field-error").inner_text()


def test_joint_limits_and_kinds(page: Any) -> None:
    page.locator("#example").select_option("merlet-pyramid")
    page.wait_for_function(
        "() => window.__explore.S.problem.joints && window.__explore.drawn.gen >= window.__explore.S.gen"
    )
    with_joints = float(page.locator("#area").get_attribute("data-area"))
    gen = _set_slider(page, '[aria-label="joints.base pyramid tilt"]', 5)
    page.wait_for_function(WAIT_DRAWN, arg=gen)
    tilted = _problem(page)
    assert float(page.locator("#area").get_attribute("data-area")) == pytest.approx(
        hexdesign.allowable_region(hexdesign.parse_problem(tilted)).area, rel=1e-12
    )
    page.locator("#kind-joints").uncheck()
    page.wait_for_function(WAIT_DRAWN, arg=gen + 1)
    without = {k: v for k, v in tilted.items() if k != "joints"}
    off = float(page.locator("#area").get_attribute("data-area"))
    assert off == pytest.approx(
        hexdesign.allowable_region(hexdesign.parse_problem(without)).area, rel=1e-12
    )
    assert off > with_joints


def test_trajectory_points_are_added_and_edited(page: Any) -> None:
    card = page.locator('[data-path="trajectories[0].path"]')
    card.get_by_role("button", name="add (copy of the last)").click()
    field = page.locator('[data-path="trajectories[0].path[2][0]"]')
    field.wait_for()
    path = [list(p) for p in DEMO.trajectories[0].path]
    new = [-0.6 * path[-1][0], *path[-1][1:]]  # a copy of the last point, x moved
    field.fill(_js(new[0]))
    page.wait_for_function(WAIT_DRAWN, arg=page.evaluate("() => window.__explore.S.gen"))
    problem = _problem(page)
    assert problem["trajectories"][0]["path"] == [*path, new]
    expected = hexdesign.allowable_region(hexdesign.parse_problem(problem)).area
    assert float(page.locator("#area").get_attribute("data-area")) == pytest.approx(
        expected, rel=1e-12
    )
    # Remove it again: back to the demo's region.
    page.locator('[data-path="trajectories[0].path[2]"]').get_by_role("button", name="×").click()
    page.wait_for_function(WAIT_DRAWN, arg=page.evaluate("() => window.__explore.S.gen"))
    demo = hexdesign.allowable_region(hexdesign.example_problem("demo")).area
    assert float(page.locator("#area").get_attribute("data-area")) == pytest.approx(demo, rel=1e-12)


def test_unknown_keys_get_a_generic_editor(page: Any) -> None:
    """A key the page does not know (e.g. workspaces): its numbers are fields, the
    library's verdict on it is shown in its section."""
    problem = hexdesign.problem_to_dict(hexdesign.example_problem("demo"))
    z = DEMO.trajectories[0].path[0][2]
    problem["workspaces"] = [{"orientation": [0, 0, 0], "z": [z - 10, z + 10], "radius": 4}]
    page.evaluate("p => loadProblem(p)", problem)
    radius = page.locator('[data-path="workspaces[0].radius"]')
    assert radius.input_value() == "4"
    assert page.locator('[data-path="workspaces[0].z[1]"]').input_value() == _js(z + 10)
    radius.fill("5")
    assert page.evaluate("() => window.__explore.S.problem.workspaces[0].radius") == 5
    try:
        hexdesign.parse_problem(page.evaluate("() => window.__explore.S.problem"))
    except hexdesign.ProblemError as exc:  # this version of the library does not know the key
        note = page.locator(f'.field-error[data-for="{exc.location}"]')
        note.wait_for()
        assert note.inner_text() == exc.message
    else:  # it does: the region is computed with it
        page.wait_for_function(WAIT_DRAWN, arg=page.evaluate("() => window.__explore.S.gen"))


def test_edits_in_a_burst_draw_only_the_last(page: Any) -> None:
    """Each edit aborts the request before it: only the newest problem is drawn."""
    strokes = [round(f * RHO_MAX) for f in (0.97, 0.98, 0.99, 1.01, 1.02)]
    gens = page.evaluate(
        """(strokes) => {
            window.__explore.drawLog.length = 0;
            const s = document.querySelector('#all-rho_max'), out = [];
            for (const v of strokes) {
                s.value = String(v);
                s.dispatchEvent(new Event('input', {bubbles: true}));
                out.push(window.__explore.S.gen);
            }
            return out;
        }""",
        strokes,
    )
    page.wait_for_function(WAIT_DRAWN, arg=gens[-1])
    page.wait_for_timeout(300)  # an overtaken answer arriving late would be drawn by now
    assert page.evaluate("() => window.__explore.drawLog") == [gens[-1]]
    expected = hexdesign.allowable_region(hexdesign.parse_problem(_problem(page))).area
    assert {leg["rho_max"] for leg in _problem(page)["legs"]} == {strokes[-1]}
    assert float(page.locator("#area").get_attribute("data-area")) == pytest.approx(
        expected, rel=1e-12
    )


def test_export_geojson_from_the_page(page: Any, tmp_path: Path, live_out: Path) -> None:
    import json

    with page.expect_download() as info:
        page.locator("#export-geojson").click()
    saved = tmp_path / "regions.geojson"
    info.value.save_as(saved)
    data = json.loads(saved.read_text(encoding="utf-8"))
    assert data == json.loads((live_out / "regions.geojson").read_text(encoding="utf-8"))
    whole = [
        f
        for f in data["features"]
        if f["properties"]["region"] == "allowable"
        and "leg" not in f["properties"]
        and "bound" not in f["properties"]
    ]
    assert [f["properties"]["area"] for f in whole] == [
        hexdesign.allowable_region(hexdesign.parse_problem(_problem(page))).area
    ]
