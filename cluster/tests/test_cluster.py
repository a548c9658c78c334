"""The sharded pipeline on a local Ray cluster (a head and two worker nodes on loopback)
gives the same files as one `run-suite` process, also when a worker dies mid-shard.

Both runs use the same work-folder path (the one-machine run is moved aside first), since
stage keys and manifests name the input files by path.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

from cluster import loopback  # first: keeps Ray on 127.0.0.1
from cluster import run_suite
import ray

REPO = Path(__file__).resolve().parents[2]
TINY = Path(__file__).resolve().parent / "suite-micro.yaml"
SHARDS = 3


def orchestrator() -> str:
    """$ORCHESTRATOR_BIN (scripts/test.sh sets it), else the build cargo test makes."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    path = os.environ.get("ORCHESTRATOR_BIN") or str(target / "debug" / "orchestrator")
    assert Path(path).exists(), f"build the orchestrator first (cargo build -p orchestrator): {path}"
    return path


def tree(root: Path, skip: set[str]) -> dict[str, bytes]:
    """Every file under root by relative path (files that name paths name the same work
    folder in both runs, so the bytes compare as they are)."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        if p.is_file() and not (set(rel.parts) & skip):
            out[str(rel)] = p.read_bytes()
    return out


def assert_same(a: dict[str, bytes], b: dict[str, bytes]) -> None:
    assert sorted(a) == sorted(b), f"file sets differ: {sorted(set(a) ^ set(b))}"
    differ = [k for k in a if a[k] != b[k]]
    assert not differ, f"{len(differ)} files differ, e.g. {differ[:5]}"


@pytest.fixture(scope="module")
def cluster():
    c = loopback.start(workers=2)
    yield c
    ray.shutdown()
    c.shutdown()


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    """One `run-suite` process; returns (work path to reuse, its outputs moved aside)."""
    base = tmp_path_factory.mktemp("suite")
    work, results = base / "work", base / "results"
    subprocess.run(
        [orchestrator(), "run-suite", "--config", str(TINY), "--work-dir", str(work), "--results-dir", str(results)],
        cwd=REPO,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    kept = base / "single"
    kept.mkdir()
    work.rename(kept / "work")
    results.rename(kept / "results")
    return work, results, kept / "work", kept / "results"


def launch(cluster, work: Path, results: Path, *extra: str) -> None:
    code = run_suite.main(
        [
            "--address", cluster.address,
            "--config", str(TINY),
            "--work-dir", str(work),
            "--results-dir", str(results),
            "--shards", str(SHARDS),
            "--orchestrator", orchestrator(),
            *extra,
        ]
    )
    assert code == 0


def test_sharded_suite_equals_one_process(cluster, single):
    work, results, single_work, single_results = single
    launch(cluster, work, results)
    # Stage folders (parts/ is the cluster's scratch) and the results, report.md and its
    # report.html aside (they state wall time and revision), are byte-identical.
    assert_same(tree(single_work, set()), tree(work, {"parts"}))
    reports = {"report.md", "report.html"}
    assert_same(tree(single_results, reports), tree(results, reports))
    # Featurization and evaluation really ran in parts.
    for stage in ("featurize", "evaluate"):
        done = list((work / "parts" / "tasks").glob(f"{stage}-*.done"))
        assert len(done) == SHARDS, stage
    # The evaluation merge, not the final run-suite, produced the episode records.
    merged = [p for p in (work / "parts").glob("eval-*/part-*") if (p / "records.json").exists()]
    assert len(merged) == SHARDS
    shutil.move(str(work), str(work.parent / "cluster-work"))
    shutil.move(str(results), str(results.parent / "cluster-results"))


def test_killed_worker_is_retried_and_nothing_is_lost_or_doubled(cluster, single):
    work, results, single_work, _ = single
    victim = f"featurize-00001-of-{SHARDS:05d}"
    markers = work / "parts" / "tasks"
    killed: dict[str, object] = {}

    def kill_first_attempt():
        deadline = time.time() + 240
        while time.time() < deadline and not killed:
            for m in markers.glob(f"{victim}.*.started") if markers.is_dir() else []:
                pid = int(m.name.split(".")[1])
                part = next((work / "parts").glob("store-*"), None)
                killed["complete_before"] = part is not None and (part / "part-00001-of-00003" / "order.json").exists()
                os.kill(pid, signal.SIGKILL)
                killed["pid"] = pid
                return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_first_attempt)
    killer.start()
    launch(cluster, work, results, "--stages", "data")
    killer.join()
    assert "pid" in killed, "the featurize shard never started"
    assert killed["complete_before"] is False, "the shard had finished before the kill"
    # The killed attempt never finished; a retry in another worker did.
    assert (markers / f"{victim}.{killed['pid']}.started").exists()
    retries = [m for m in markers.glob(f"{victim}.*.done")]
    assert len(retries) == 1 and str(killed["pid"]) not in retries[0].name
    # The data stages equal the one-process run's: every scenario once, same bytes.
    data = lambda root: {k: v for k, v in tree(root, {"parts"}).items() if k.startswith(("synth-", "store-"))}
    want = data(single_work)
    assert any(k.startswith("store-") for k in want)
    assert_same(want, data(work))
