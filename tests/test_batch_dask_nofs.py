"""`jawgen batch --dask` on a cluster that shares no disk (issue 21, item 2).

A scheduler (a LocalCluster with no workers of its own) and two `dask worker` processes, each started in a
mount namespace of its own (`unshare -m`) where OUTDIR's parent is a private tmpfs: a worker has its own
working directory and temp folder there and cannot write the client's OUTDIR at all (as root, permissions
would deny nothing; the namespace does). The default mode sends each part's folder back to the client and
gives the same folders and summary.csv as the local run, byte for byte; `--shared-fs` (the workers write
OUTDIR themselves) then loses every folder, and no such part is reported ok."""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys

import pytest

from jawgen import batch

try:
    from .conftest import PARTS, ROOT
except ImportError:  # pragma: no cover
    from conftest import PARTS, ROOT

OPTS = {"report": False, "jaws": "tips", "robust": False}
#: an outline part that designs, one without a design, a mesh part (its mesh travels inside the loaded Part)
NAMES = ("triangle.toml", "no-grasp-plate.toml", "l-bracket.toml")

WORKER = (
    'mount -t tmpfs tmpfs "$1" && mkdir -p "$2/tmp" && cd "$2" && TMPDIR="$2/tmp" exec "$3" -m '
    'distributed.cli.dask_worker "$4" --nthreads 1 --nworkers 1 --no-dashboard --local-directory "$2/tmp"'
)


def _can_unshare(tmp_path) -> bool:
    probe = tmp_path / "probe"
    probe.mkdir()
    try:
        r = subprocess.run(
            ["unshare", "-m", "sh", "-c", f'mount -t tmpfs tmpfs "{probe}"'], capture_output=True, timeout=20
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


@pytest.fixture(scope="module")
def no_fs_cluster(tmp_path_factory):
    """(client, hidden): a Client of a scheduler whose two workers see a private tmpfs over `hidden`."""
    distributed = pytest.importorskip("dask.distributed")
    base = tmp_path_factory.mktemp("nofs")
    if not sys.platform.startswith("linux") or shutil.which("unshare") is None or not _can_unshare(base):
        pytest.skip("needs `unshare -m` and tmpfs mounts (Linux, root or user namespaces)")
    hidden = base / "client"                                 # OUTDIR's parent: private to each worker
    hidden.mkdir()
    cluster = distributed.LocalCluster(n_workers=0, processes=True, dashboard_address=None)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT)] + [p for p in
                                                                       os.environ.get("PYTHONPATH", "").split(
                                                                           os.pathsep) if p]),
           "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}
    workers = [
        subprocess.Popen(
            [
                "unshare",
                "-m",
                "sh",
                "-c",
                WORKER,
                "sh",
                str(hidden),
                str(hidden / f"w{k}"),
                sys.executable,
                cluster.scheduler_address,
            ],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for k in range(2)
    ]
    client = distributed.Client(cluster.scheduler_address)
    try:
        client.wait_for_workers(2, timeout=120)
        yield client, hidden
    finally:
        client.close()
        for w in workers:                                        # ours: stopped by their own pids
            w.terminate()
        for w in workers:
            try:
                w.wait(timeout=30)
            except subprocess.TimeoutExpired:
                w.kill()
        cluster.close()


@pytest.fixture(scope="module")
def part_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("nofs-in")
    for name in NAMES:
        shutil.copy(PARTS / name, d / name)
    shutil.copytree(PARTS / "meshes", d / "meshes")
    return d


def _tree(folder) -> dict:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def _csv_without_time(path) -> list:
    import csv

    with open(path, newline="", encoding="utf-8") as fh:
        return [{k: v for k, v in r.items() if k != "time_s"} for r in csv.DictReader(fh)]


@pytest.mark.slow
def test_folders_come_back_to_the_client(no_fs_cluster, part_dir, tmp_path):
    client, hidden = no_fs_cluster
    local = batch.run_batch(part_dir, tmp_path / "local", jobs=1, **OPTS)
    out = hidden / "out"
    remote = batch.run_batch(part_dir, out, dask=client, **OPTS)
    assert [r.status for r in remote.rows] == [r.status for r in local.rows]
    assert "ok" in [r.status for r in local.rows] and "no design" in [r.status for r in local.rows]
    assert _csv_without_time(out / "summary.csv") == _csv_without_time(tmp_path / "local" / "summary.csv")
    for row in local.rows:
        want, got = _tree(tmp_path / "local" / row.part), _tree(out / row.part)
        assert sorted(got) == sorted(want) and got == want, row.part          # byte for byte
    # landed atomically: no temporary folders left
    assert not list(out.glob(".*tmp*"))


@pytest.mark.slow
def test_shared_fs_mode_without_a_shared_disk_reports_no_ok(no_fs_cluster, part_dir):
    client, hidden = no_fs_cluster
    out = hidden / "shared"
    res = batch.run_batch(part_dir, out, dask=client, shared_fs=True, **OPTS)
    assert all(r.status == "error" and "did not reach" in r.message for r in res.rows), res.rows
    assert res.exit_code == 3 and sorted(p.name for p in out.iterdir()) == ["summary.csv"]


def test_a_folder_missing_a_listed_file_is_not_ok(tmp_path):
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "design.json").write_text('{"files": ["jaw.stl", "checks.json"]}', encoding="utf-8")
    (tmp_path / "p" / "checks.json").write_text("{}", encoding="utf-8")
    assert "jaw.stl (listed in design.json) did not arrive" in batch.folder_problem(tmp_path / "p")
    (tmp_path / "p" / "jaw.stl").write_bytes(b"solid")
    assert batch.folder_problem(tmp_path / "p") is None
    (tmp_path / "p" / "design.json").write_text(
        '{"files": {"jaw.stl": "%s"}}' % hashlib.sha256(b"other").hexdigest(), encoding="utf-8")
    assert "differs from the SHA-256" in batch.folder_problem(tmp_path / "p")
    assert batch.folder_problem(tmp_path / "nothing").endswith("design.json did not arrive")
