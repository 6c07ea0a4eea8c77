"""The explorer's endpoints, without a browser (Starlette's TestClient on the real app)."""

from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

pytest.importorskip("starlette", reason="the explorer needs: pip install 'hexdesign[explore]'")

import hexdesign
from hexdesign.explore import compute


def _post(client: Any, url: str, body: Any) -> Any:
    return client.post(url, json=body)


def _area(data: dict[str, Any], **kw: Any) -> float:
    return hexdesign.allowable_region(hexdesign.parse_problem(data), **kw).area


def test_page_and_assets_are_served(client: Any) -> None:
    page = client.get("/")
    assert page.status_code == 200 and '<svg id="plane"' in page.text
    # Every asset is local: no address outside the server in the page or its script.
    for url in ("/static/app.js", "/static/style.css"):
        asset = client.get(url)
        assert asset.status_code == 200 and len(asset.text) > 1000
        assert "http://" not in asset.text.replace("http://www.w3.org/2000/svg", "")
        assert "https://" not in asset.text
    assert "https://" not in page.text and "http://" not in page.text


def test_state_is_the_starting_problem(client: Any, demo: dict[str, Any]) -> None:
    state = client.get("/api/state").json()
    assert state["problem"] == demo
    assert "demo" in state["examples"] and state["kinds"][0] == "length"
    assert state["limits"]["max_body_bytes"] == compute.MAX_BODY_BYTES


def test_region_is_allowable_region_of_the_edited_problem(
    client: Any, demo: dict[str, Any]
) -> None:
    for leg in demo["legs"]:
        leg["rho_max"] = 0.97 * leg["rho_max"]  # shorter strokes
    answer = _post(client, "/api/region", {"problem": demo})
    assert answer.status_code == 200
    data = answer.json()
    expected = hexdesign.allowable_region(hexdesign.parse_problem(demo))
    assert data["area"] == expected.area
    assert data["area"] != _area(hexdesign.problem_to_dict(hexdesign.example_problem("demo")))
    assert len(data["legs"]) == 6
    assert data["leg_areas"] == [g.area for g in expected.legs]
    inner = hexdesign.allowable_region(
        hexdesign.parse_problem(demo), bound="inner", window=expected.window
    )
    assert data["inner_area"] == inner.area <= data["area"]
    assert data["window"] == {"R1": list(expected.window.R1), "r1": list(expected.window.r1)}
    assert data["units"] == hexdesign.parse_problem(demo).units == demo["units"]


def test_tolerance_is_passed_on(client: Any, demo: dict[str, Any]) -> None:
    data = _post(client, "/api/region", {"problem": demo, "tolerance": 1e-3}).json()
    assert data["area"] == _area(demo, tolerance=1e-3) != _area(demo)
    bad = _post(client, "/api/region", {"problem": demo, "tolerance": 0.5})
    assert bad.status_code == 422 and bad.json()["error"]["location"] == "tolerance"


def test_details_are_best_design_and_attribution(client: Any, demo: dict[str, Any]) -> None:
    data = _post(client, "/api/details", {"problem": demo}).json()
    choice = hexdesign.best_design(hexdesign.parse_problem(demo))
    assert choice.buildable and choice.best is not None
    design = data["design"]
    assert design["R1"] == choice.R1 > 0 and design["r1"] == choice.r1 > 0
    assert design["plane"] == [choice.best.R1, choice.best.r1]
    assert design["turned"] == {"base": choice.turned[0], "platform": choice.turned[1]}
    assert design["tolerance"] == choice.tolerance and design["condition"] == choice.condition
    assert design["verified"] and design["buildable"]
    assert data["design_requirement"] == choice.requirement == ""
    points = data["attribution"]["points"]
    assert len(points) >= compute.ATTRIBUTION_SAMPLES * 0.9
    legs = {p[2] for p in points}
    assert legs <= set(range(7)) and len(legs - {0}) >= 2
    assert math.isclose(sum(s["share"] for s in data["attribution"]["shares"]), 1.0)


def test_empty_region_says_why(client: Any) -> None:
    p = hexdesign.problem_to_dict(hexdesign.example_problem("merlet-trajectory0"))
    region = _post(client, "/api/region", {"problem": p}).json()
    assert region["area"] == 0.0 and "leg" in region["empty_reason"]
    details = _post(client, "/api/details", {"problem": p}).json()
    assert details["design"] is None and details["design_empty_reason"]


def test_kinds_turned_off(client: Any) -> None:
    p = hexdesign.problem_to_dict(hexdesign.example_problem("merlet-pyramid"))
    with_joints = _post(client, "/api/region", {"problem": p}).json()
    without = _post(client, "/api/region", {"problem": p, "kinds": {"joints": False}}).json()
    stripped = {k: v for k, v in p.items() if k != "joints"}
    assert "joints" in with_joints["kinds"] and "joints" not in without["kinds"]
    assert without["area"] == _area(stripped) > with_joints["area"] == _area(p)
    assert without["kinds_off"] == ["joints"]
    bad = _post(client, "/api/region", {"problem": p, "kinds": {"length": False}})
    assert bad.status_code == 422 and bad.json()["error"]["location"] == "kinds"


def test_effective_problem_drops_per_leg_limits() -> None:
    p = hexdesign.problem_to_dict(hexdesign.example_problem("merlet-pyramid"))
    p["legs"][0]["platform_joint"] = {"cone": {"axis": [0, 0, 1], "half_angle": 30}}
    off = compute.effective_problem(p, {"joints"})
    assert "joints" not in off and all("platform_joint" not in leg for leg in off["legs"])
    assert "platform_joint" in p["legs"][0]  # the edited problem is left alone


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("legs", 2, "rho_max"), "4x5"),
        (("legs", 2, "rho_max"), 10),  # below rho_min
        (("trajectories", 1, "path", 0, 2), ""),
        (("trajectories", 0, "orientation"), [0, 1]),
    ],
)
def test_bad_input_names_the_field(
    client: Any, demo: dict[str, Any], path: tuple[Any, ...], value: Any
) -> None:
    target: Any = demo
    for part in path[:-1]:
        target = target[part]
    target[path[-1]] = value
    with pytest.raises(hexdesign.ProblemError) as expected:
        hexdesign.parse_problem(demo)
    for url in ("/api/region", "/api/details", "/api/export/yaml"):
        answer = _post(client, url, {"problem": demo, "R1": 30, "r1": 10})
        assert answer.status_code == 422, url
        error = answer.json()["error"]
        assert error["message"] == expected.value.message
        assert error["location"] == expected.value.location
        assert error["location"].startswith(f"{path[0]}[{path[1]}]")


def test_unknown_keys_are_refused_by_the_library(client: Any, demo: dict[str, Any]) -> None:
    demo["workspaces"] = [{"z": [20, 30]}]
    error = _post(client, "/api/region", {"problem": demo}).json()["error"]
    with pytest.raises(hexdesign.ProblemError) as expected:
        hexdesign.parse_problem(demo)
    assert error["location"] == expected.value.location


@pytest.mark.parametrize(
    ("content", "headers", "status"),
    [
        (b"[1, 2", {"content-type": "application/json"}, 400),
        (b'{"problem": NaN}', {"content-type": "application/json"}, 400),
        (b"[]", {"content-type": "application/json"}, 400),
        (b'{"problem": [1]}', {"content-type": "application/json"}, 400),
        (b'{"problem": {}}', {"content-type": "text/plain"}, 415),
        (b"[" * 100_000 + b"]" * 100_000, {"content-type": "application/json"}, 400),
        (b" " * (compute.MAX_BODY_BYTES + 1), {"content-type": "application/json"}, 413),
    ],
)
def test_malformed_requests_are_refused(
    client: Any, content: bytes, headers: dict[str, str], status: int
) -> None:
    for url in ("/api/region", "/api/check", "/api/export/report"):
        answer = client.post(url, content=content, headers=headers)
        assert answer.status_code == status, (url, answer.text[:200])
        assert answer.json()["error"]["message"]
    assert client.get("/api/state").status_code == 200  # still serving


def test_problem_size_is_bounded(out_dir: Path, demo: dict[str, Any], client_class: Any) -> None:
    from hexdesign.explore.server import create_app

    TestClient = client_class

    app = create_app(hexdesign.example_problem("demo"), out_dir, max_sets=100)
    x, y, z = demo["trajectories"][0]["path"][0]
    demo["trajectories"][0]["path"] = [[x, y, z + 0.01 * k] for k in range(20)]
    with TestClient(app) as c:
        for url in ("/api/region", "/api/export/geojson", "/api/export/report"):
            answer = _post(c, url, {"problem": demo})
            assert answer.status_code == 413
            message = answer.json()["error"]["message"]
            assert "exceeds the limit of 100" in message and "--max-sets" in message
    assert not out_dir.exists()  # nothing written


def test_stale_requests_are_dropped(client: Any, demo: dict[str, Any]) -> None:
    fresh = _post(client, "/api/region", {"problem": demo, "client": "a", "generation": 5})
    assert fresh.status_code == 200 and fresh.json()["generation"] == 5
    old = _post(client, "/api/region", {"problem": demo, "client": "a", "generation": 4})
    assert old.status_code == 409 and old.json()["stale"]
    other = _post(client, "/api/region", {"problem": demo, "client": "b", "generation": 1})
    assert other.status_code == 200  # generations are per page


def test_generations_drop_work_overtaken_while_it_ran() -> None:
    g = compute.Generations(max_clients=2)
    g.note("a", "region", 1)
    assert not g.is_stale("a", "region", 1)
    g.note("a", "region", 2)  # the next edit arrives while 1 computes
    assert g.is_stale("a", "region", 1) and not g.is_stale("a", "region", 2)
    assert not g.is_stale("a", "check", 1)
    g.note("b", "region", 1)
    g.note("c", "region", 1)  # "a" is forgotten: at most two clients
    assert not g.is_stale("a", "region", 1)


def test_check_is_check_design(client: Any, demo: dict[str, Any]) -> None:
    problem = hexdesign.parse_problem(demo)
    choice = hexdesign.best_design(problem)
    bounds = hexdesign.allowable_region(problem).bounds
    assert bounds is not None
    outside = (1.05 * bounds[2], bounds[1] + 0.1 * (bounds[3] - bounds[1]))  # right of the region
    for R1, r1 in ((choice.R1, choice.r1), outside):
        answer = _post(client, "/api/check", {"problem": demo, "R1": R1, "r1": r1})
        assert answer.status_code == 200
        data = answer.json()
        verdict = hexdesign.check_design(problem, R1, r1)
        assert data["valid"] == verdict.valid and data["margin"] == verdict.margin
        assert data["reasons"] == verdict.reasons()[: len(data["reasons"])]
        assert verdict.worst is not None and data["worst"]["text"] == verdict.worst.reason()
        for i, row in enumerate(data["legs"]):
            mine = [it.margin for it in verdict.items if i + 1 in it.legs]
            assert row["length"] == min(mine)
        robot = data["robot"]
        assert len(robot["base"]) == 6 and len(robot["trajectories"]) == 3
        a0 = robot["base"][0]
        assert math.isclose(math.hypot(a0[0], a0[1]), R1) and a0[2] == 0.0
    assert (
        _post(client, "/api/check", {"problem": demo, "R1": outside[0], "r1": outside[1]}).json()[
            "valid"
        ]
        is False
    )
    bad = _post(client, "/api/check", {"problem": demo, "R1": "x", "r1": 1})
    assert bad.status_code == 422 and bad.json()["error"]["location"] == "R1"


def test_export_yaml_loads_back_unchanged(client: Any, demo: dict[str, Any], out_dir: Path) -> None:
    demo["legs"][0]["rho_max"] += 2.25
    x, y, z = demo["trajectories"][0]["path"][-1]
    demo["trajectories"][0]["path"].append([x + 1.5, y - 2.0, z + 2.0])
    answer = _post(client, "/api/export/yaml", {"problem": demo})
    assert answer.status_code == 200
    assert answer.headers["x-written-to"] == "problem.yaml"
    written = out_dir / "problem.yaml"
    assert written.read_text(encoding="utf-8") == answer.text
    expected = hexdesign.problem_to_dict(hexdesign.parse_problem(demo))
    assert hexdesign.problem_to_dict(hexdesign.load_problem(written)) == expected
    assert yaml.safe_load(answer.text) == expected
    assert sorted(p.name for p in out_dir.iterdir()) == ["problem.yaml"]


def test_export_geojson(client: Any, demo: dict[str, Any], out_dir: Path) -> None:
    answer = _post(client, "/api/export/geojson", {"problem": demo})
    assert answer.status_code == 200
    data = json.loads((out_dir / "regions.geojson").read_text(encoding="utf-8"))
    assert data == answer.json()
    plain = hexdesign.allowable_region(hexdesign.parse_problem(demo))
    whole = [
        f
        for f in data["features"]
        if f["properties"] == {"region": "allowable", "area": plain.area, "empty": False}
    ]
    assert len(whole) == 1
    assert {f["properties"].get("bound") for f in data["features"]} == {None, "inner", "outer"}


def test_export_report(client: Any, demo: dict[str, Any], out_dir: Path) -> None:
    answer = _post(client, "/api/export/report", {"problem": demo})
    assert answer.status_code == 200 and answer.headers["x-written-to"] == "report/report.html"
    assert answer.text == (out_dir / "report" / "report.html").read_text(encoding="utf-8")
    assert json.loads((out_dir / "report" / "report.json").read_text())["problem"] == demo
    assert [p.name for p in out_dir.iterdir()] == ["report"]


def test_example_route(client: Any) -> None:
    data = client.get("/api/example/merlet-pyramid").json()
    assert data["problem"] == hexdesign.problem_to_dict(hexdesign.example_problem("merlet-pyramid"))
    assert client.get("/api/example/nope").status_code == 404


def test_hosts_are_checked_when_asked(out_dir: Path, client_class: Any) -> None:
    from hexdesign.explore.server import create_app

    TestClient = client_class

    app = create_app(hexdesign.example_problem("demo"), out_dir, allowed_hosts=["127.0.0.1"])
    with TestClient(app, base_url="http://127.0.0.1") as c:
        assert c.get("/api/state").status_code == 200
        assert c.get("/api/state", headers={"host": "evil.example"}).status_code == 400


def test_the_request_body_is_not_changed(client: Any, demo: dict[str, Any]) -> None:
    body = {"problem": demo, "kinds": {"joints": False}}
    before = copy.deepcopy(body)
    compute.region(body)
    assert body == before


def _send(url: str, body: dict[str, Any]) -> int:
    import urllib.error
    import urllib.request

    request = urllib.request.Request(
        url, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(request, timeout=60) as answer:
            return int(answer.status)
    except urllib.error.HTTPError as exc:
        return int(exc.code)


def test_a_newer_edit_drops_the_slow_one(live_server: str, demo: dict[str, Any]) -> None:
    """On a real server: a slow computation overtaken by the next edit is not answered."""
    import threading

    slow = copy.deepcopy(demo)
    # Twelve spirals of 130 points around the demo's working height, each at its own
    # orientation, at a fine tolerance: about two seconds of computing (the demo's
    # straight paths take milliseconds).
    z = demo["trajectories"][0]["path"][0][2]
    slow["trajectories"] = [
        {
            "orientation": [10.0 * j, 3.0 * j, -10.0 * j],
            "path": [
                [0.1 * k * math.cos(0.37 * k + j), 0.1 * k * math.sin(0.37 * k + j), z + 0.05 * k]
                for k in range(130)
            ],
        }
        for j in range(12)
    ]
    url = live_server + "api/region"
    status: dict[str, int] = {}
    first = threading.Thread(
        target=lambda: status.update(
            slow=_send(url, {"problem": slow, "tolerance": 1e-6, "client": "t", "generation": 1})
        )
    )
    first.start()
    time.sleep(0.3)  # the slow one computes
    status["fast"] = _send(url, {"problem": demo, "client": "t", "generation": 2})
    first.join()
    assert status == {"slow": 409, "fast": 200}
