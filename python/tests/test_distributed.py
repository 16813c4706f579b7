"""attitude.distributed.map_logs on a 2-worker Dask LocalCluster: one row per log, equal to the
CLI's `attitude run` (status counts) and `attitude eval` (BROAD errors)."""

import os

import numpy as np
import pytest

import attitude
from conftest import read_cli_csv, run_cli

try:
    import distributed
except ImportError:  # pragma: no cover
    if os.environ.get("ATTITUDE_PY_STRICT"):
        raise
    pytest.skip("dask[distributed] not installed (pip install ./python[dask])", allow_module_level=True)


def test_package_imports_without_dask():
    import subprocess
    import sys

    code = "import sys; sys.modules['dask'] = None; sys.modules['distributed'] = None; import attitude, attitude.distributed; print('ok')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/")
    assert r.stdout.strip() == "ok", r.stderr


@pytest.mark.parametrize("no_mag", [False, True])
def test_map_logs_equals_cli(broad, cli, tmp_path, no_mag):
    from attitude.distributed import map_logs

    paths = [p for p in broad if os.path.basename(p)[:2] in ("02", "07", "25", "32")]
    assert len(paths) == 4
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            rows = map_logs(client, paths, no_mag=no_mag)
    assert [r["name"] for r in rows] == [os.path.basename(p)[: -len(".csv.gz")] for p in paths]
    mode = "6d" if no_mag else "9d"
    for p, r in zip(paths, rows):
        est = tmp_path / (r["name"] + ".csv")
        args = ["run", p, "-o", est] + (["--no-mag"] if no_mag else [])
        run_cli(cli, *args)
        c = read_cli_csv(est)
        assert r["samples"] == len(c["t"])
        for _, text, bit in attitude._BITS:
            want = sum(1 for s in c["status"] if text in s.split("|"))
            assert r[f"status_{text}"] == want, (r["name"], text)
        ev = run_cli(cli, "eval", est, "--truth", p, "--csv", "--mode", mode).stdout.splitlines()
        want = dict(zip(ev[0].split(","), ev[1].split(",")))
        assert r["evaluated"] == int(want["evaluated"])
        for k in ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"):
            assert r[k] == float(want[k]), (r["name"], k)


def test_map_logs_errors_and_no_truth(tmp_path):
    from attitude.distributed import map_logs, run_log

    p = tmp_path / "a.csv"
    rows = ["t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z"] + [f"{k * 0.01},0,0,0.1,0,0,9.81" for k in range(300)]
    p.write_text("\n".join(rows) + "\n")
    r = run_log(str(p), filter="mahony", kp=1.0)
    assert r["samples"] == 300 and r["total_rmse_deg"] is None and r["status_init"] == 1 and r["status_gyr"] == 299
    with pytest.raises(ValueError, match="filter must be one of"):
        run_log(str(p), filter="kalman")
    with pytest.raises(ValueError, match="offline"):
        run_log(str(p), filter="mahony", offline=True)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            out = map_logs(client, str(tmp_path), filter="madgwick")
            assert len(out) == 1 and out[0]["name"] == "a"
            with pytest.raises(ValueError, match="unknown parameter"):
                map_logs(client, [str(p)], filter="madgwick", kp=1.0)
