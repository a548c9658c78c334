"""A local Ray cluster on loopback only, for the tests and the benchmark.

Ray normally binds its services to the machine's outward address; with this variable unset
to 0 before `ray` is imported it uses 127.0.0.1 (Ray's own switch for single-machine
clusters), so every process and all traffic stay on loopback.
"""

import os

os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"

from ray.cluster_utils import Cluster  # noqa: E402

LOOPBACK = "127.0.0.1"
OBJECT_STORE_BYTES = 80 * 1024 * 1024


def start(workers: int, cpus_per_worker: int = 1) -> Cluster:
    """A head that runs no tasks (0 CPUs) and `workers` worker nodes, all on 127.0.0.1."""
    c = Cluster(
        initialize_head=True,
        head_node_args={
            "num_cpus": 0,
            "include_dashboard": False,
            "node_ip_address": LOOPBACK,
            "object_store_memory": OBJECT_STORE_BYTES,
        },
    )
    for _ in range(workers):
        c.add_node(num_cpus=cpus_per_worker, node_ip_address=LOOPBACK, object_store_memory=OBJECT_STORE_BYTES)
    c.wait_for_nodes()
    assert c.address.startswith(LOOPBACK), c.address
    return c
