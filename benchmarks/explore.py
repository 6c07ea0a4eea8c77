"""``python -m benchmarks.explore``: the explorer's latency, from an input event to the redrawn region.

A real explorer (uvicorn on a free loopback port, in a thread) serves the demo; Debian's
chromium, driven by Playwright, loads the page. Each run moves the "rho_max (all legs)"
slider to a new value (a new problem each time: no cache helps) and the page reports,
with ``performance.now()``, when the frame showing the new region has been painted
(``__explore.drawn``) and when the deepest design and the boundary's attribution that
follow it have been (``__explore.detailsDrawn``). The latency is that time minus the
time of the input event. Median of ``--repeats`` runs after three warm-up runs. The
strokes tried are 97 % to 103 % of the demo's own ``rho_max``. The region is timed
again while the design of the edit before is computing on the server (the design, a
search of about half a second, is a second request that must not delay the region).

The baseline, in the same run: the server's own computing time for the region
(``compute_ms`` of the same requests), and :func:`hexdesign.explore.compute.region`
called in this process on the same problems (no HTTP, no browser).

``--screenshots DIR`` also writes the documentation's screenshots
(``DIR/explore-*.png``; see docs/explore.md). The target is 150 ms (issue 18).

    python -m benchmarks.explore                    # the numbers
    python -m benchmarks.explore --json out.json    # and a JSON report
    python -m benchmarks.explore --screenshots docs/images
"""

from __future__ import annotations

import argparse
import copy
import json
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

#: Debian's chromium (``.ci/run`` installs it) and the flags it runs headless with,
#: offline; the browser tests (tests/conftest.py) use the same.
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
TARGET_MS = 150.0

_MOVE = """async (v) => {
    const X = window.__explore, s = document.querySelector('#all-rho_max');
    const t0 = performance.now();
    s.value = String(v);
    s.dispatchEvent(new Event('input', {bubbles: true}));
    const g = X.S.gen;
    await new Promise((done) => {
        const tick = () => (X.detailsDrawn.gen >= g ? done() : setTimeout(tick, 2));
        tick();
    });
    return {region: X.drawn.t - t0, details: X.detailsDrawn.t - t0, gen: g,
            drawn: X.drawn.gen, server: X.S.region.compute_ms,
            server_details: X.S.details.compute_ms, area: X.S.region.area};
}"""

# The same while the design of the edit before is being computed on the server: the
# first move's region is drawn, its design requested (after the page's pause), then
# the second move is timed to its region; the design's search must not delay it.
_MOVE_WHILE_DESIGNING = """async ([v1, v2]) => {
    const X = window.__explore, s = document.querySelector('#all-rho_max');
    const wait = (cond) => new Promise((done) => {
        const tick = () => (cond() ? done() : setTimeout(tick, 2));
        tick();
    });
    s.value = String(v1);
    s.dispatchEvent(new Event('input', {bubbles: true}));
    const g1 = X.S.gen;
    await wait(() => X.drawn.gen >= g1);
    await new Promise((done) => setTimeout(done, 250));  // its design is computing now
    const t0 = performance.now();
    s.value = String(v2);
    s.dispatchEvent(new Event('input', {bubbles: true}));
    const g = X.S.gen;
    await wait(() => X.drawn.gen >= g);
    const region = X.drawn.t - t0, server = X.S.region.compute_ms;
    await wait(() => X.detailsDrawn.gen >= g);
    return {region, gen: g, drawn: X.drawn.gen, server};
}"""

# Zoom on the whole robot's region: a fraction of the plot, offset to the right (R1 units).
_ZOOM = """([fraction, shift]) => {
    const S = window.__explore.S, b = S.region.bounds;
    const box = document.getElementById('plane').getBoundingClientRect();
    const m = {l: 62, r: 14, t: 12, b: 46}, pw = box.width - m.l - m.r, ph = box.height - m.t - m.b;
    const k = fraction * Math.min(pw / (b[2] - b[0]), ph / (b[3] - b[1]));
    const cx = (b[0] + b[2]) / 2 + shift, cy = (b[1] + b[3]) / 2;
    S.view = {k, tx: m.l + pw / 2 - k * cx, ty: m.t + ph / 2 + k * cy};
    S.userView = true;
    applyView();
}"""


def _stats(xs: list[float]) -> dict[str, Any]:
    s = sorted(xs)
    q1, _, q3 = statistics.quantiles(s, n=4) if len(s) >= 4 else (s[0], 0.0, s[-1])
    return {
        "median": statistics.median(s),
        "min": s[0],
        "q1": q1,
        "q3": q3,
        "max": s[-1],
        "n": len(s),
    }


def _value(rho_max: float, i: int) -> float:
    """The ``i``-th stroke tried: distinct values from 97 % to 103 % of the problem's own
    ``rho_max`` (the region is never empty), on the slider's 0.1 steps."""
    return round(rho_max * (0.97 + 0.01 * ((i * 0.61) % 6.0)), 1)


def run(repeats: int, screenshots: Path | None) -> dict[str, Any]:
    from playwright.sync_api import sync_playwright

    import hexdesign
    from hexdesign.explore import compute
    from hexdesign.explore.server import create_app, start_in_thread

    problem = hexdesign.example_problem("demo")
    rho_max = max(leg.rho_max for leg in problem.legs)
    samples: list[dict[str, Any]] = []
    with (
        tempfile.TemporaryDirectory(prefix="hexdesign-explore-bench-") as out,
        start_in_thread(
            create_app(problem, Path(out), allowed_hosts=["127.0.0.1", "localhost"])
        ) as server,
        sync_playwright() as p,
    ):
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1500, "height": 940})
        page.goto(server.url)
        page.wait_for_function("window.__explore && window.__explore.detailsDrawn.gen >= 1")
        for i in range(3):  # warm-up: imports, JIT, caches of the browser
            page.evaluate(_MOVE, _value(rho_max, 1000 + i))
        for i in range(repeats):
            sample = page.evaluate(_MOVE, _value(rho_max, i))
            if sample["drawn"] != sample["gen"]:
                raise RuntimeError(
                    f"run {i}: the page drew generation {sample['drawn']}, not {sample['gen']}"
                )
            samples.append(sample)
        busy: list[dict[str, Any]] = []
        for i in range(repeats):
            pair = [_value(rho_max, 3000 + 2 * i), _value(rho_max, 3001 + 2 * i)]
            sample = page.evaluate(_MOVE_WHILE_DESIGNING, pair)
            if sample["drawn"] != sample["gen"]:
                raise RuntimeError(f"run {i}: the page drew {sample['drawn']}, not {sample['gen']}")
            busy.append(sample)
        if screenshots is not None:
            _screenshots(page, screenshots, problem)
        browser.close()

    # The baseline: the same computation in this process, on the same problems.
    data = hexdesign.problem_to_dict(problem)
    direct = []
    for i in range(-1, repeats):
        body = copy.deepcopy({"problem": data})
        for leg in body["problem"]["legs"]:
            leg["rho_max"] = _value(rho_max, i + 2000 if i < 0 else i) + 1e-7  # not cached
        t0 = time.perf_counter()
        compute.region(body)
        if i >= 0:
            direct.append(1000.0 * (time.perf_counter() - t0))
    region = _stats([s["region"] for s in samples])
    return {
        "case": f"demo, rho_max of every leg moved ({_value(rho_max, 0):g} to "
        f"{round(rho_max * 1.03, 1):g} {problem.units or 'length units'})",
        "repeats": repeats,
        "target_ms": TARGET_MS,
        "input_to_region_ms": region,
        "input_to_design_and_attribution_ms": _stats([s["details"] for s in samples]),
        "input_to_region_while_designing_ms": _stats([s["region"] for s in busy]),
        "server_region_compute_ms": _stats([s["server"] for s in samples]),
        "server_details_compute_ms": _stats([s["server_details"] for s in samples]),
        "in_process_region_ms": _stats(direct),
        "ratio_region_to_in_process": region["median"] / statistics.median(direct),
        "meets_target": region["median"] <= TARGET_MS,
        "environment": {
            "python": sys.version.split()[0],
            "machine": platform.machine(),
            "chromium": CHROMIUM,
        },
        "command": "python -m benchmarks.explore",
    }


def _screenshots(page: Any, folder: Path, problem: Any) -> None:
    """The documentation's screenshots of the demo (docs/explore.md shows them)."""
    import hexdesign

    folder.mkdir(parents=True, exist_ok=True)
    leg = problem.legs[2]
    page.evaluate(_MOVE, leg.rho_max)  # back to the demo's strokes
    page.click("#zoom-fit")
    page.click("#inspect-best")
    page.wait_for_function("() => window.__explore.checked >= 1")
    page.screenshot(path=str(folder / "explore-overview.png"))
    # Zoomed on the whole robot's region; an invalid design clicked, its worst pose: just
    # right of the region, at a tenth of its height.
    bounds = hexdesign.allowable_region(problem).bounds
    assert bounds is not None
    bad = (1.02 * bounds[2], bounds[1] + 0.1 * (bounds[3] - bounds[1]))
    assert not hexdesign.check_design(problem, *bad).valid
    page.evaluate(_ZOOM, [0.7, 0.03 * (bounds[2] - bounds[0])])
    x, y = page.evaluate(
        """([R1, r1]) => { const v = window.__explore.S.view, box = document.getElementById('plane').getBoundingClientRect();
                   return [box.left + v.tx + v.k * R1, box.top + v.ty - v.k * r1]; }""",
        list(bad),
    )
    page.mouse.click(x, y)
    page.wait_for_function("() => window.__explore.checked >= 2")
    page.screenshot(path=str(folder / "explore-design.png"))
    # A bad number typed: the message next to the field.
    page.locator('[data-path="legs[2].rho_max"]').fill("4x5")
    page.locator(".field-error").wait_for()
    page.screenshot(
        path=str(folder / "explore-error.png"), clip={"x": 0, "y": 0, "width": 1500, "height": 560}
    )
    page.locator('[data-path="legs[2].rho_max"]').fill(f"{leg.rho_max:g}")
    page.locator(".field-error").wait_for(state="detached")
    # Joint limits: the paper's pyramid at the base joints, tilted by 4 degrees.
    page.locator("#example").select_option("merlet-pyramid")
    page.wait_for_function(
        "() => window.__explore.S.problem.joints && window.__explore.detailsDrawn.gen >= window.__explore.S.gen"
    )
    page.evaluate(
        """() => { const s = document.querySelector('[aria-label="joints.base pyramid tilt"]');
                   s.value = '4'; s.dispatchEvent(new Event('input', {bubbles: true})); }"""
    )
    page.wait_for_function("() => window.__explore.detailsDrawn.gen >= window.__explore.S.gen")
    page.locator("summary", has_text="Strokes").click()  # folded, to show the joints
    page.evaluate(_ZOOM, [0.35, 0.0])
    if page.locator("#inspect-best").is_enabled():  # a buildable design remains
        page.click("#inspect-best")
    else:  # none is buildable: a design inside the region, its joint margins
        tilted = hexdesign.parse_problem(page.evaluate("() => window.__explore.S.problem"))
        inside = hexdesign.allowable_region(tilted, bound="inner").common.point_on_surface()
        page.evaluate("([R1, r1]) => requestCheck(R1, r1)", [inside.x, inside.y])
    page.wait_for_function("() => window.__explore.checked >= 3")
    page.screenshot(path=str(folder / "explore-joints.png"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.explore", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--repeats", type=int, default=25, help="measured runs (default 25)")
    parser.add_argument("--json", metavar="FILE", help="also write the report as JSON")
    parser.add_argument("--screenshots", metavar="DIR", help="write the docs' screenshots there")
    args = parser.parse_args(argv)
    if not Path(CHROMIUM).exists():
        print(
            f"benchmarks.explore: no chromium at {CHROMIUM} (apt-get install chromium)",
            file=sys.stderr,
        )
        return 2
    report = run(args.repeats, Path(args.screenshots) if args.screenshots else None)
    r, d = report["input_to_region_ms"], report["input_to_design_and_attribution_ms"]
    s, b = report["server_region_compute_ms"], report["in_process_region_ms"]
    print(f"explorer latency, {report['case']}, median of {report['repeats']} runs (ms):")
    print(
        f"  input -> region redrawn:              {r['median']:7.1f}  [q1 {r['q1']:.1f}, q3 {r['q3']:.1f}]  target <= {TARGET_MS:.0f}: {'met' if report['meets_target'] else 'NOT MET'}"
    )
    w = report["input_to_region_while_designing_ms"]
    print(
        f"  input -> region redrawn, the previous design computing: {w['median']:.1f}  [q1 {w['q1']:.1f}, q3 {w['q3']:.1f}]"
    )
    print(
        f"  input -> design and attribution drawn: {d['median']:6.1f}  [q1 {d['q1']:.1f}, q3 {d['q3']:.1f}]"
    )
    print(
        f"  baseline: server compute of the region {s['median']:6.1f}; in-process compute.region {b['median']:.1f}"
    )
    print(
        f"  ratio region redrawn / in-process compute: {report['ratio_region_to_in_process']:.2f}"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    if args.screenshots:
        print(
            f"wrote {args.screenshots}/explore-overview.png, explore-design.png, "
            "explore-error.png, explore-joints.png"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
