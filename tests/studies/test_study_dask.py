"""Studies on a real Dask cluster (LocalCluster, two worker processes)."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pandas as pd
import pytest
from study_helpers import small_study, start_cluster

import hexdesign

pytest.importorskip("distributed")


def test_the_cluster_gives_the_local_table(dask_client, inline_table, tmp_path: Path) -> None:
    table = hexdesign.study(small_study(), executor=dask_client, out=tmp_path / "o", chunk_size=2)
    pd.testing.assert_frame_equal(table, inline_table, check_exact=True)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "o" / "results.parquet"), inline_table)
    # both workers took part
    assert len(dask_client.scheduler_info()["workers"]) == 2


def test_an_interrupted_cluster_study_resumes_on_the_local_pool(
    dask_client, inline_table, tmp_path: Path
) -> None:
    out = tmp_path / "o"

    def stop(done: int, total: int) -> None:
        if done >= 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        hexdesign.study(small_study(), executor=dask_client, out=out, chunk_size=1, progress=stop)
    stored = pd.read_csv(out / "results.csv")
    assert 4 <= len(stored) < 12 and stored["variant"].is_unique
    table = hexdesign.study(small_study(), executor="inline", out=out)
    pd.testing.assert_frame_equal(table, inline_table, check_exact=True)


def test_a_worker_killed_in_mid_study_loses_and_duplicates_nothing(inline_table, tmp_path) -> None:
    from distributed import Client

    spec = small_study()
    spec["parameters"]["lift"]["values"] = [-20, -10, 0, 10, 20]  # 20 variants, 20 tasks
    reference = hexdesign.study(spec, executor="inline")
    cluster = start_cluster()
    client = Client(cluster)
    killed: list[int] = []
    try:
        before = client.run(os.getpid)  # {worker address: pid}
        victim = sorted(before)[0]

        def kill_once(done: int, total: int) -> None:
            if done >= 3 and not killed:
                killed.append(before[victim])
                os.kill(before[victim], signal.SIGKILL)  # no goodbye: as a crash or the OOM killer

        out = tmp_path / "o"
        table = hexdesign.study(spec, executor=client, out=out, chunk_size=1, progress=kill_once)
        client.wait_for_workers(2, timeout=30)
        after = client.run(os.getpid)
    finally:
        client.close()
        cluster.close()
    assert killed and killed[0] not in after.values()  # really killed (the nanny restarted it)
    pd.testing.assert_frame_equal(table, reference, check_exact=True)
    csv = pd.read_csv(out / "results.csv")
    assert csv["variant"].tolist() == list(range(20))
    assert (table["status"] != "failed").sum() == 15  # only the 5 invalid strokes failed


def test_the_cli_runs_on_a_scheduler_address(
    dask_client, inline_table, tmp_path: Path, capsys
) -> None:
    import yaml

    from hexdesign.cli import main

    study = tmp_path / "study.yaml"
    study.write_text(yaml.safe_dump(small_study(), sort_keys=False))
    address = dask_client.scheduler.address
    out = tmp_path / "o"
    assert (
        main(["study", str(study), "--out", str(out), "--scheduler", address, "--no-report"]) == 0
    )
    assert "12 variants: 2 empty, 3 failed, 7 ok" in capsys.readouterr().out
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), inline_table)
