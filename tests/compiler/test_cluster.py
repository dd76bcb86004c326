"""Calibration and verify on a Dask cluster (plancc.sim.pool.DaskPool): the
same table and the same report as the local processes, for the same seed,
whatever the number of workers; a scheduler that does not answer is one
line and exit code 5."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from distributed import Client, LocalCluster

from plancc import api
from plancc.calibration.build import build_table
from plancc.calibration.uncertainty import Uncertainty
from plancc.cli.main import main
from plancc.mechanics.transitions import rest_states

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_a_table_on_the_cluster_is_the_local_one(cluster):
    part, rig, _ = api.load_inputs(ROOT / "parts/triangle.json")
    rests = rest_states(part.geometry)
    unc = Uncertainty(mu=(0.1, 0.2), trials=2, coarse_deg=20.0, fine_deg=10.0)
    local = build_table(part.geometry, rig, rests, unc, jobs=1)
    seen = []
    remote = build_table(part.geometry, rig, rests, unc, scheduler=cluster.scheduler_address,
                         progress=lambda done, total, phase: seen.append((done, total, phase)))
    assert json.dumps(remote.as_json(), sort_keys=True) == json.dumps(local.as_json(), sort_keys=True)
    assert seen and seen[-1][0] == seen[-1][1]            # progress came back from the cluster
    with Client(cluster.scheduler_address) as client:
        assert len(client.scheduler_info()["workers"]) == 2


def test_verify_on_the_cluster_reports_what_the_local_run_does(cluster, capsys):
    args = ["verify", str(ROOT / "parts/house.json"), str(ROOT / "tests/vectors/house-known-a-to-e.bin"),
            "--trials", "6", "--json", "--quiet", "--mu", "0.1..0.2"]
    assert main(args + ["--jobs", "1"]) == 0
    local = json.loads(capsys.readouterr().out)
    assert main(args + ["--scheduler", cluster.scheduler_address]) == 0
    remote = json.loads(capsys.readouterr().out)
    local["settings"].pop("jobs")
    remote["settings"].pop("jobs")
    assert remote == local


def test_no_scheduler_is_one_line_and_exit_5(capsys, tmp_path):
    code = main(["verify", str(ROOT / "parts/house.json"), str(ROOT / "tests/vectors/house-known-a-to-e.bin"),
                 "--trials", "2", "--quiet", "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert code == 5 and err.count("\n") == 1 and "no Dask scheduler answers there" in err
