"""`run-suite` on a Ray cluster: the orchestrator's stages as Ray tasks (docs/cluster.md).

    python -m cluster.run_suite --address ray://HEAD:10001 --preset paper \\
        --work-dir /shared/runs/paper --shards 64

Order: synth parts → merge → index → featurize parts → merge → score parts (heuristic scores,
rarity histograms) → merge (the scouts train there, on a GPU when the cluster has one) → one
training task per agent and seed (one GPU each when there are GPUs) → evaluation parts (every
driver on the part's evaluation scenarios) → merge → `run-suite` on the finished stages, which
finds everything cached and writes the table. The work folder and the repository must be on storage
every node sees at the same path.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import ray

from cluster import tasks
from cluster.tasks import Step, launcher_env, run_step

REPO = Path(__file__).resolve().parent.parent


def default_orchestrator() -> str:
    env = os.environ.get("ORCHESTRATOR_BIN")
    if env:
        return env
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "orchestrator"
        if p.exists():
            return str(p)
    return str(target / "release" / "orchestrator")


class Pipeline:
    """The steps of one suite run and the options every command shares."""

    def __init__(self, args: argparse.Namespace):
        self.bin = str(Path(args.orchestrator).resolve())
        self.repo = str(Path(args.repo).resolve())
        self.work = str(Path(args.work_dir).resolve())
        self.shards = args.shards
        self.threads = args.threads_per_task
        self.cpus = args.cpus_per_task
        self.suite = []
        if args.config:
            self.suite += ["--config", str(Path(args.config).resolve())]
        else:
            self.suite += ["--preset", args.preset]
        if args.data:
            self.suite += ["--data", *args.data]
        self.suite += ["--work-dir", self.work]
        self.seeds = ["--seeds", str(args.seeds)] if args.seeds else []
        self.results = str(Path(args.results_dir).resolve()) if args.results_dir else None
        self.env = launcher_env()
        self.markers = os.path.join(self.work, "parts", "tasks")
        self.report: list[dict] = []

    def step(self, label: str, *argv: str, threads: int | None = None) -> Step:
        return Step(
            label=label,
            argv=[self.bin, *argv],
            cwd=self.repo,
            markers=self.markers,
            env=self.env,
            threads=threads,
        )

    def run(self, steps: list[Step], num_cpus: float | None = None, num_gpus: float = 0) -> list[dict]:
        """Runs the steps as Ray tasks at once and waits for all (in order of the steps)."""
        opts = {"num_cpus": self.cpus if num_cpus is None else num_cpus, "num_gpus": num_gpus}
        t0 = time.perf_counter()
        refs = [run_step.options(**opts).remote(s) for s in steps]
        out = ray.get(refs)
        wall = time.perf_counter() - t0
        for r in out:
            r["batch_wall_s"] = wall
            self.report.append(r)
            print(f"  {r['label']:<34} {r['seconds']:8.2f} s on {r['host']} (pid {r['pid']})", flush=True)
        return out

    def parts(self, stage: str) -> list[Step]:
        n = self.shards
        return [
            self.step(f"{stage}-{i:05d}-of-{n:05d}", "shard", stage, "--shard", f"{i}/{n}", *self.suite, threads=self.threads)
            for i in range(n)
        ]

    def merge(self, stage: str) -> Step:
        return self.step(f"merge-{stage}", "merge", stage, "--shards", str(self.shards), *self.suite)

    def plan(self) -> dict:
        (out,) = self.run([self.step("plan", "shard", "plan", *self.seeds, *self.suite)])
        return json.loads(out["stdout"])

    def data_stages(self, plan: dict) -> None:
        """Everything up to the merged store."""
        if plan["synth"]:
            print("synth", flush=True)
            self.run(self.parts("synth"))
            self.run([self.merge("synth")])
        print("index", flush=True)
        self.run([self.step("index", "shard", "index", *self.suite)])
        print("featurize", flush=True)
        self.run(self.parts("featurize"))
        self.run([self.merge("featurize")])

    def model_stages(self, plan: dict, gpus: bool) -> None:
        """Scores, training, and the evaluation and report of run-suite."""
        g = 1 if gpus else 0
        print("score", flush=True)
        self.run(self.parts("score"))
        self.run([self.merge("score")], num_gpus=g)
        print(f"train ({len(plan['agents'])} agents x {len(plan['seeds'])} seeds, {'GPU' if gpus else 'CPU'})", flush=True)
        steps = [
            self.step(f"train-{a}-seed-{s}", "shard", "train", "--agent", a, "--seed", str(s), *self.suite)
            for s in plan["seeds"]
            for a in plan["agents"]
        ]
        self.run(steps, num_gpus=g)
        print("evaluate", flush=True)
        n = self.shards
        parts = [
            self.step(f"evaluate-{i:05d}-of-{n:05d}", "shard", "evaluate", "--shard", f"{i}/{n}", *self.seeds, *self.suite, threads=self.threads)
            for i in range(n)
        ]
        self.run(parts, num_gpus=g)
        self.run([self.step("merge-evaluate", "merge", "evaluate", "--shards", str(n), *self.seeds, *self.suite)])
        print("report", flush=True)
        final = ["run-suite", *self.seeds, *self.suite]
        if self.results:
            final += ["--results-dir", self.results]
        self.run([self.step("run-suite", *final)], num_gpus=g)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cluster.run_suite", description=__doc__.split("\n\n")[0])
    p.add_argument("--address", required=True, help="Ray cluster: ray://HOST:PORT, HOST:PORT or auto")
    p.add_argument("--preset", default="smoke", help="preset in configs/ (smoke, quick, paper)")
    p.add_argument("--config", help="a suite config file instead of a preset")
    p.add_argument("--data", nargs="+", help="WOMD Scenario files (default: the built-in synthetic corpus)")
    p.add_argument("--work-dir", required=True, help="stage outputs, on storage every node sees")
    p.add_argument("--results-dir", help="results folder (default results/<name> in the repository)")
    p.add_argument("--seeds", type=int, help="training seeds per agent (overrides the preset)")
    p.add_argument("--shards", type=int, default=8, help="parts per data stage (default 8)")
    p.add_argument("--cpus-per-task", type=float, default=1, help="Ray CPUs a data task asks for")
    p.add_argument("--threads-per-task", type=int, default=None, help="RAYON_NUM_THREADS of a data task (default: the node's cores)")
    p.add_argument("--gpus", choices=["auto", "yes", "no"], default="auto", help="train on GPU tasks (auto: when the cluster has GPUs)")
    p.add_argument("--stages", choices=["all", "data"], default="all", help="data: stop after the merged store")
    p.add_argument("--orchestrator", default=default_orchestrator(), help="the orchestrator binary (same path on every node)")
    p.add_argument("--repo", default=str(REPO), help="repository root, the tasks' working folder (same path on every node)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.shards < 1:
        raise SystemExit("--shards must be at least 1")
    # The task code travels with the tasks (pickled by value), so worker nodes need Ray and
    # the orchestrator binary but not this package.
    ray.cloudpickle.register_pickle_by_value(tasks)
    ray.init(address=args.address, log_to_driver=False)
    try:
        pipe = Pipeline(args)
        t0 = time.perf_counter()
        plan = pipe.plan()
        pipe.data_stages(plan)
        if args.stages == "all":
            gpus = args.gpus == "yes" or (args.gpus == "auto" and ray.cluster_resources().get("GPU", 0) >= 1)
            pipe.model_stages(plan, gpus)
        report = os.path.join(pipe.work, "parts", "tasks", "report.json")
        with open(report, "w") as f:
            json.dump({"wall_s": time.perf_counter() - t0, "tasks": pipe.report}, f, indent=1)
        print(f"done in {time.perf_counter() - t0:.1f} s; task report {report}")
    finally:
        ray.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
