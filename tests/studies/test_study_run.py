"""Running studies: executors agree, failures get rows, interrupted studies resume."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from study_helpers import SMALL_RHO_MAX, demo_strokes, small_study

import hexdesign
from hexdesign.studies import ResultsMismatchError, parse_study, variants
from hexdesign.studies.evaluate import evaluate_variant


class Stop(Exception):
    pass


def stop_after(k: int):
    def progress(done: int, total: int) -> None:
        if done >= k:
            raise Stop(done)

    return progress


def test_the_reference_table_has_every_variant_once(inline_table: pd.DataFrame) -> None:
    assert inline_table["variant"].tolist() == list(range(12))
    assert set(inline_table["status"]) == {"ok", "failed", "empty"}
    # the grid varies the last parameter fastest
    assert inline_table[["rho_max", "lift"]].iloc[:4].values.tolist() == [
        [SMALL_RHO_MAX[0], -20.0],
        [SMALL_RHO_MAX[0], 0.0],
        [SMALL_RHO_MAX[0], 20.0],
        [SMALL_RHO_MAX[1], -20.0],
    ]


def test_a_variant_that_raises_gets_its_row_and_the_study_goes_on(inline_table) -> None:
    failed = inline_table[inline_table["status"] == "failed"]
    rho_min = demo_strokes()[0]
    assert failed["rho_max"].tolist() == [SMALL_RHO_MAX[0]] * 3  # under the demo's rho_min
    assert all(
        r.startswith(
            f"ProblemError: variant: legs[0].rho_max: expected rho_max > rho_min = {rho_min:g}"
        )
        for r in failed["reason"]
    )
    assert failed["tolerance"].isna().all() and not failed["verified"].any()
    ok = inline_table[inline_table["status"] == "ok"]
    assert len(ok) >= 6 and ok["verified"].all() and (ok["tolerance"] > 0).all()


def test_rows_match_the_public_api_on_the_variants_problem(inline_table) -> None:
    row = inline_table.iloc[7]  # the demo's own rho_max, lift 0: the demo itself
    assert (row["rho_max"], row["lift"]) == (demo_strokes()[1], 0.0)
    # The row is best_design's lean path, exactly ...
    choice = hexdesign.best_design(hexdesign.example_problem("demo"), lean=True)
    assert choice.lean
    assert (
        row["R1"] == choice.R1 and row["r1"] == choice.r1 and row["tolerance"] == choice.tolerance
    )
    assert row["area"] == choice.regions.area
    # ... which chooses what the full search (`hexdesign design`) chooses, to the
    # inscribed-circle search's accuracy.
    full = hexdesign.best_design(hexdesign.example_problem("demo"))
    acc = full.parts[0].accuracy + choice.parts[0].accuracy
    assert row["tolerance"] == pytest.approx(full.tolerance, abs=acc)
    assert math.dist((row["R1"], row["r1"]), (full.R1, full.r1)) <= 10 * acc


def test_a_too_large_variant_gets_its_row(monkeypatch: pytest.MonkeyPatch) -> None:
    import hexdesign.regions

    study = parse_study(small_study())
    monkeypatch.setattr(hexdesign.regions, "MAX_SETS", 10)
    row = evaluate_variant(study, 7, variants(study)[7])
    assert row["status"] == "failed"
    assert row["reason"].startswith("ProblemTooLargeError: ")
    assert row["variant"] == 7 and row["rho_max"] == demo_strokes()[1]


def test_an_exception_of_any_kind_gets_its_row(monkeypatch: pytest.MonkeyPatch) -> None:
    study = parse_study(small_study())

    def broken(*args, **kwargs):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(hexdesign, "best_design", broken)
    row = evaluate_variant(study, 4, variants(study)[4])
    assert (row["status"], row["reason"]) == ("failed", "ZeroDivisionError: boom")


def test_a_process_pool_gives_the_same_table(pool, inline_table) -> None:
    table = hexdesign.study(small_study(), executor=pool, chunk_size=2)
    pd.testing.assert_frame_equal(table, inline_table, check_exact=True)


def test_the_default_local_pool_gives_the_same_table(tmp_path: Path, inline_table) -> None:
    table = hexdesign.study(small_study(), workers=2, out=tmp_path / "o")
    pd.testing.assert_frame_equal(table, inline_table, check_exact=True)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "o" / "results.parquet"), table)
    csv = pd.read_csv(tmp_path / "o" / "results.csv", keep_default_na=False, na_values=[""])
    assert csv["variant"].tolist() == list(range(12))
    assert csv["tolerance"].equals(table["tolerance"])  # floats written exactly (repr)
    assert not (tmp_path / "o" / "parts").exists()


def test_an_interrupted_study_resumes_where_it_stopped(tmp_path: Path, pool, inline_table) -> None:
    out = tmp_path / "o"
    with pytest.raises(Stop):
        hexdesign.study(small_study(), out=out, executor=pool, chunk_size=1, progress=stop_after(3))
    stored = pd.read_csv(out / "results.csv")
    assert 3 <= len(stored) < 12
    assert stored["variant"].is_unique
    assert list((out / "parts").glob("part-*.parquet"))  # flushed on the way out
    assert not (out / "results.parquet").exists()
    seen: list[int] = []
    table = hexdesign.study(
        small_study(), out=out, executor=pool, chunk_size=1, progress=lambda d, t: seen.append(d)
    )
    assert seen[0] == len(stored)  # finished variants are not recomputed
    assert seen[-1] == 12 and len(seen) == 1 + 12 - len(stored)
    pd.testing.assert_frame_equal(table, inline_table, check_exact=True)
    csv = pd.read_csv(out / "results.csv")
    assert csv["variant"].tolist() == list(range(12))  # no duplicates, sorted at the end
    # a finished study is read back, not recomputed
    seen.clear()
    again = hexdesign.study(
        small_study(), out=out, executor=pool, progress=lambda d, t: seen.append(d)
    )
    assert seen == [12]
    pd.testing.assert_frame_equal(again, inline_table, check_exact=True)


def test_a_half_written_csv_line_is_dropped_on_resume(tmp_path: Path, inline_table) -> None:
    out = tmp_path / "o"
    with pytest.raises(Stop):
        hexdesign.study(
            small_study(), out=out, executor="inline", chunk_size=1, progress=stop_after(5)
        )
    with open(out / "results.csv", "a") as stream:
        stream.write(f"11,{SMALL_RHO_MAX[-1]},20.0,ok,,12")  # a kill in mid-line
    table = hexdesign.study(small_study(), out=out, executor="inline")
    pd.testing.assert_frame_equal(table, inline_table, check_exact=True)
    assert pd.read_csv(out / "results.csv")["variant"].tolist() == list(range(12))


def test_another_study_in_the_same_folder_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "o"
    hexdesign.study(small_study(), out=out, executor="inline")
    before = sorted(p.name for p in out.iterdir())
    other = small_study()
    other["parameters"]["lift"]["values"] = [-1, 0, 1]
    with pytest.raises(ResultsMismatchError, match="holds the results of another study"):
        hexdesign.study(other, out=out, executor="inline")
    assert sorted(p.name for p in out.iterdir()) == before


def test_samples_are_seeded_and_within_bounds() -> None:
    spec = {
        "problem": {"example": "demo"},
        "parameters": {
            "a": {"layout": "base_separation", "range": [4, 28]},
            "b": {"path": "legs[*].rho_max", "range": [600, 700]},
        },
        "sampling": {"method": "halton", "n": 16, "seed": 3},
    }
    first, again = variants(parse_study(spec)), variants(parse_study(spec))
    assert first == again and len(first) == 16
    assert all(4 <= v["a"] <= 28 and 600 <= v["b"] <= 700 for v in first)
    spec["sampling"] = {"method": "sobol", "n": 16, "seed": 4}
    sobol = variants(parse_study(spec))
    assert sobol != first and len({(v["a"], v["b"]) for v in sobol}) == 16


def test_a_zip_pairs_values() -> None:
    spec = {
        "problem": {"example": "demo"},
        "sampling": "zip",
        "parameters": {
            "a": {"path": "legs[0].alpha", "values": [30, 31, 32]},
            "b": {"path": "legs[0].beta", "values": [80, 81, 82]},
        },
    }
    assert variants(parse_study(spec)) == [
        {"a": 30.0, "b": 80.0},
        {"a": 31.0, "b": 81.0},
        {"a": 32.0, "b": 82.0},
    ]


def test_criterion_at_the_deepest_design_is_the_public_index(inline_table) -> None:
    spec = small_study(criterion={"name": "dexterity", "samples": 5})
    spec["parameters"]["rho_max"]["values"] = [demo_strokes()[1]]
    table = hexdesign.study(spec, executor="inline")
    row = table.iloc[1]
    expected = hexdesign.performance(
        hexdesign.example_problem("demo"), row["R1"], row["r1"], samples=5
    )
    assert row["criterion"] == expected.dexterity.value
    assert math.isfinite(row["criterion"]) and row["criterion"] >= 1.0


def _forkserver_children() -> set[int]:
    import psutil

    out = set()
    for child in psutil.Process().children(recursive=True):
        try:
            if "forkserver" in " ".join(child.parent().cmdline()):
                out.add(child.pid)
        except psutil.Error:
            pass
    return out


def test_a_local_worker_killed_in_mid_study_is_replaced(tmp_path: Path, inline_table) -> None:
    import os
    import signal

    pytest.importorskip("psutil")
    others = _forkserver_children()  # workers of other pools (the shared fixture's)
    killed: list[int] = []

    def kill_once(done: int, total: int) -> None:
        if done >= 2 and not killed:
            ours = sorted(_forkserver_children() - others)
            assert ours, "no worker process of the study's own pool found"
            killed.append(ours[0])
            os.kill(ours[0], signal.SIGKILL)

    table = hexdesign.study(
        small_study(), workers=2, chunk_size=1, out=tmp_path / "o", progress=kill_once
    )
    assert killed
    pd.testing.assert_frame_equal(table, inline_table, check_exact=True)
    assert pd.read_csv(tmp_path / "o" / "results.csv")["variant"].tolist() == list(range(12))


def test_criterion_at_the_optimum_is_optimize_design() -> None:
    spec = {
        "problem": {"example": "demo"},
        "parameters": {"rho_max": {"path": "legs[*].rho_max", "values": [620.0]}},
        "criterion": {"name": "velocity", "at": "optimum", "margin": 5.0, "samples": 5},
    }
    row = hexdesign.study(spec, executor="inline").iloc[0]
    study = parse_study(spec)
    problem = hexdesign.studies.build_problem(study, {"rho_max": 620.0})
    best = hexdesign.optimize_design(problem, "velocity", samples=5, margin=5.0)
    assert (row["criterion"], row["criterion_R1"], row["criterion_r1"]) == (
        best.value,
        best.R1,
        best.r1,
    )
    assert row["status"] == "ok" and row["criterion"] > 0


def test_empty_rows_carry_the_requirement_of_the_public_api(inline_table) -> None:
    study = parse_study(small_study())
    empty = inline_table[inline_table["status"] == "empty"]
    assert len(empty) >= 1
    for row in empty.to_dict("records"):
        variant = {p.name: row[p.name] for p in study.parameters}
        choice = hexdesign.best_design(hexdesign.studies.build_problem(study, variant))
        assert not choice.found
        assert (row["requirement"], row["empty_reason"]) == (
            choice.requirement,
            choice.empty_reason,
        )
        assert math.isnan(row["R1"]) and math.isnan(row["tolerance"])


def test_a_chunk_sent_to_a_pool_broken_meanwhile_is_sent_again(inline_table) -> None:
    """A worker that dies between two reads of the results breaks the pool before the
    next submit (ProcessPoolExecutor.submit then raises): the chunk is run on the new pool."""
    import os
    import signal
    import time

    from hexdesign.studies.evaluate import evaluate_chunk
    from hexdesign.studies.executors import backend_for

    study = parse_study(small_study())
    items = list(enumerate(variants(study)))
    backend = backend_for(None, evaluate_chunk, study, workers=1)
    try:
        backend.submit(0, items[:1])
        rows = dict(backend.finished())
        pid = next(iter(backend.executor._processes))  # type: ignore[attr-defined]
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 30
        while not backend.executor._broken and time.monotonic() < deadline:  # type: ignore[attr-defined]
            time.sleep(0.05)
        assert backend.executor._broken  # type: ignore[attr-defined]
        backend.submit(1, items[1:2])  # no BrokenProcessPool here
        while backend.pending():
            rows.update(backend.finished())
    finally:
        backend.close()
    assert sorted(rows) == [0, 1]
    for key in (0, 1):
        got = pd.DataFrame(rows[key])
        expected = inline_table.iloc[[key]].reset_index(drop=True)
        assert got["status"].tolist() == expected["status"].tolist()
        for column in ("R1", "r1", "tolerance"):
            assert np.array_equal(got[column], expected[column], equal_nan=True)
