"""One pipeline step as a Ray task: an `orchestrator` subprocess on whichever node Ray picks.

A task writes a marker `<work>/parts/tasks/<label>.<pid>.started` (the pid is the Ray
worker's, so a test can kill the process running a given shard), runs the command with the
orchestrator bound to the worker's life (Linux PR_SET_PDEATHSIG: if the worker dies, so does
its subprocess, and no orphan keeps writing beside the retry), and returns its wall time.

A worker that dies (killed, out of memory, node lost) is a system failure: Ray runs the task
again, up to `max_retries` times. A command that exits non-zero is a failure of the inputs
or the program; it is raised at once and not retried.
"""

from __future__ import annotations

import ctypes
import os
import signal
import socket
import subprocess
import time
from dataclasses import dataclass, field

import ray

# Variables the orchestrator's behaviour depends on: taken from the launcher's environment,
# and removed from the task's when the launcher has none (Ray sets OMP_NUM_THREADS to a
# task's CPU count, which would change torch's thread count and so its sums).
FORWARDED_ENV = ("OMP_NUM_THREADS", "LD_LIBRARY_PATH", "LIBTORCH_USE_PYTORCH", "RUST_BACKTRACE")

# How many times Ray reruns a task whose worker died.
MAX_RETRIES = 3


@dataclass
class Step:
    """A command line to run in `cwd` and the label its marker and report carry."""

    label: str
    argv: list[str]
    cwd: str
    markers: str
    env: dict[str, str | None] = field(default_factory=dict)
    threads: int | None = None


def _die_with_parent() -> None:
    """Runs in the child before exec: SIGKILL it when the worker that started it dies."""
    pr_set_pdeathsig = 1
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)


def launcher_env() -> dict[str, str | None]:
    """The forwarded variables as the launcher sees them (None: unset in the task)."""
    return {k: os.environ.get(k) for k in FORWARDED_ENV}


def _task_env(step: Step) -> dict[str, str]:
    env = dict(os.environ)
    for k, v in step.env.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    if step.threads is not None:
        env["RAYON_NUM_THREADS"] = str(step.threads)
    return env


@ray.remote(max_retries=MAX_RETRIES, retry_exceptions=False)
def run_step(step: Step) -> dict:
    os.makedirs(step.markers, exist_ok=True)
    pid = os.getpid()
    marker = os.path.join(step.markers, f"{step.label}.{pid}.started")
    with open(marker, "w") as f:
        f.write(f"{socket.gethostname()} {pid} {time.time():.3f}\n")
    started = time.perf_counter()
    proc = subprocess.run(
        step.argv,
        cwd=step.cwd,
        env=_task_env(step),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_die_with_parent,
    )
    seconds = time.perf_counter() - started
    if proc.returncode != 0:
        raise RuntimeError(
            f"{step.label}: `{' '.join(step.argv)}` exited {proc.returncode}\n"
            f"{proc.stderr[-4000:]}"
        )
    os.replace(marker, marker[: -len(".started")] + ".done")
    return {
        "label": step.label,
        "host": socket.gethostname(),
        "pid": pid,
        "seconds": seconds,
        "stdout": proc.stdout[-4000:],
    }
