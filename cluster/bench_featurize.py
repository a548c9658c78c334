"""Benchmark: sharded featurization on a local Ray cluster against one process.

    python -m cluster.bench_featurize [--preset smoke] [--workers 2] [--shards 4]

Builds the preset's synthetic corpus once, then featurizes its training and validation
scenarios (a) in one process (`orchestrator shard featurize --shard 0/1`: the whole store,
the work of run-suite's featurize stage) and (b) as N part tasks on a local cluster (a head
with no CPUs and W one-CPU worker nodes, one featurizer thread per task) followed by the
merge, and prints the speed-up, the merge time, and the cost per task: Ray's share of a
round trip, the orchestrator's start, and the work a part repeats (each part reads and
decodes every input file to find its scenarios).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from cluster import loopback  # first: keeps Ray on 127.0.0.1
from cluster import run_suite, tasks
import ray
from cluster.tasks import Step, launcher_env, run_step


def timed(argv: list[str], cwd: str) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", default="smoke")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--shards", type=int, default=4)
    p.add_argument("--orchestrator", default=run_suite.default_orchestrator())
    a = p.parse_args()
    repo = str(run_suite.REPO)
    bin_ = str(Path(a.orchestrator).resolve())
    with tempfile.TemporaryDirectory() as tmp:
        one, many = Path(tmp, "one"), Path(tmp, "many")
        suite = lambda w: ["--preset", a.preset, "--work-dir", str(w)]
        for w in (one, many):
            subprocess.run([bin_, "shard", "synth", "--shard", "0/1", *suite(w)], cwd=repo, check=True, stdout=subprocess.DEVNULL)
            subprocess.run([bin_, "merge", "synth", "--shards", "1", *suite(w)], cwd=repo, check=True, stdout=subprocess.DEVNULL)
            subprocess.run([bin_, "shard", "index", *suite(w)], cwd=repo, check=True, stdout=subprocess.DEVNULL)
        single = timed([bin_, "shard", "featurize", "--shard", "0/1", *suite(one)], repo)

        c = loopback.start(workers=a.workers)
        ray.cloudpickle.register_pickle_by_value(tasks)
        ray.init(address=c.address, log_to_driver=False)
        try:
            env = launcher_env()
            markers = str(many / "parts" / "tasks")
            step = lambda label, *argv, threads=None: Step(label, [bin_, *argv], repo, markers, env, threads)
            # Warm the workers, then time bare round trips.
            ray.get([run_step.remote(step(f"warm-{k}", "--version")) for k in range(a.workers)])
            # Per task: Ray's share (round trip minus the command's own wall time, which the
            # task measures) and the command's start (an orchestrator process that exits at once).
            trips, starts = [], []
            for k in range(7):
                t0 = time.perf_counter()
                r = ray.get(run_step.remote(step(f"version-{k}", "--version")))
                trips.append(time.perf_counter() - t0 - r["seconds"])
                starts.append(r["seconds"])
            n = a.shards
            parts = [step(f"featurize-{i}", "shard", "featurize", "--shard", f"{i}/{n}", *suite(many), threads=1) for i in range(n)]
            t0 = time.perf_counter()
            results = ray.get([run_step.remote(s) for s in parts])
            parts_wall = time.perf_counter() - t0
            t0 = time.perf_counter()
            ray.get(run_step.remote(step("merge", "merge", "featurize", "--shards", str(n), *suite(many))))
            merge_wall = time.perf_counter() - t0
        finally:
            ray.shutdown()
            c.shutdown()
        part_seconds = [r["seconds"] for r in results]
        total = parts_wall + merge_wall
        print(f"preset {a.preset}: {a.workers} one-CPU workers, {n} parts, one featurizer thread per part")
        print(f"one process (all cores):        {single:8.2f} s")
        print(f"cluster parts (wall):           {parts_wall:8.2f} s   (parts {min(part_seconds):.2f}-{max(part_seconds):.2f} s, sum {sum(part_seconds):.2f} s)")
        print(f"cluster merge:                  {merge_wall:8.2f} s")
        print(f"cluster total:                  {total:8.2f} s   speed-up {single / total:.2f}x")
        print(f"Ray's share of a task:          {statistics.median(trips) * 1000:8.1f} ms  (median of 7 round trips, less the command)")
        print(f"orchestrator start per task:    {statistics.median(starts) * 1000:8.1f} ms  (`orchestrator --version` in a task)")
        print(f"part work / one-process work:   {sum(part_seconds) / single:8.2f}x")


if __name__ == "__main__":
    main()
