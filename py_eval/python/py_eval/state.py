"""A batched Waymax ``SimulatorState`` from the arrays of :mod:`py_eval.arrays`.

The arrays already hold Waymax's conventions (the Rust converter follows the
dataloader: −1 padding, float32 yaw wrap, per-object mean box sizes), so this only
places them in Waymax's dataclasses; nothing is recomputed. As in Waymax's WOMD
factory, ``is_controlled`` starts all false, the simulated trajectory starts as a copy
of the log (``reset`` refills it) and the timestep is 0.
"""

import jax.numpy as jnp
from waymax import datatypes

from py_eval.arrays import check_arrays


def _group(arrays, prefix):
    n = len(prefix) + 1
    return {k[n:]: jnp.asarray(v) for k, v in arrays.items() if k.startswith(prefix + ".")}


def simulator_state(arrays):
    """The batched state ``[B, ...]`` of ``arrays`` (checked first)."""
    sizes = check_arrays(arrays)
    traj = datatypes.Trajectory(**_group(arrays, "log_trajectory"))
    meta = _group(arrays, "object_metadata")
    metadata = datatypes.ObjectMetadata(
        is_controlled=jnp.zeros_like(meta["is_sdc"]), **meta)
    roadgraph = datatypes.RoadgraphPoints(**_group(arrays, "roadgraph_points"))
    lights = datatypes.TrafficLights(**_group(arrays, "log_traffic_light"))
    state = datatypes.SimulatorState(
        sim_trajectory=traj,
        log_trajectory=traj,
        log_traffic_light=lights,
        object_metadata=metadata,
        timestep=jnp.zeros((sizes["B"],), dtype=jnp.int32),
        roadgraph_points=roadgraph,
    )
    state.validate()
    return state
