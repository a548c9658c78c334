"""The arrays the Rust side passes for a batch of scenes, and their checks.

Each entry is ``"<dataclass>.<field>"`` (the Waymax ``SimulatorState`` member and the
field of its dataclass) mapped to a C-ordered numpy array, batch first, in Waymax's
dtypes with jax x64 off. The axes after the batch are objects and steps ``[B, N, T]``
for the log trajectory, objects ``[B, N]`` for metadata, points ``[B, P]`` for the
roadgraph and lights and steps ``[B, L, T]`` for traffic lights.
"""

import numpy as np

# field -> (dtype, axes after the batch)
FIELDS = {
    **{f"log_trajectory.{f}": ("float32", "NT")
       for f in ("x", "y", "z", "vel_x", "vel_y", "yaw", "length", "width", "height")},
    "log_trajectory.valid": ("bool", "NT"),
    "log_trajectory.timestamp_micros": ("int32", "NT"),
    "object_metadata.ids": ("int32", "N"),
    "object_metadata.object_types": ("int32", "N"),
    **{f"object_metadata.{f}": ("bool", "N")
       for f in ("is_sdc", "is_modeled", "is_valid", "objects_of_interest")},
    **{f"roadgraph_points.{f}": ("float32", "P")
       for f in ("x", "y", "z", "dir_x", "dir_y", "dir_z")},
    "roadgraph_points.types": ("int32", "P"),
    "roadgraph_points.ids": ("int32", "P"),
    "roadgraph_points.valid": ("bool", "P"),
    **{f"log_traffic_light.{f}": ("float32", "LT") for f in ("x", "y", "z")},
    "log_traffic_light.state": ("int32", "LT"),
    "log_traffic_light.lane_ids": ("int32", "LT"),
    "log_traffic_light.valid": ("bool", "LT"),
}


def check_arrays(arrays):
    """Checks names, dtypes and shapes; returns the sizes ``{"B", "N", "T", "P", "L"}``.

    Raises ValueError naming the first field that is missing, unknown, of the wrong
    dtype or of a shape inconsistent with the others; and if no object is the SDC.
    """
    unknown = sorted(set(arrays) - set(FIELDS))
    if unknown:
        raise ValueError(f"unknown fields {unknown}")
    sizes = {}
    for name, (dtype, axes) in FIELDS.items():
        if name not in arrays:
            raise ValueError(f"{name}: missing")
        a = arrays[name]
        if not isinstance(a, np.ndarray):
            raise ValueError(f"{name}: expected a numpy array, got {type(a).__name__}")
        if a.dtype != np.dtype(dtype):
            raise ValueError(f"{name}: dtype {a.dtype}, expected {dtype}")
        dims = "B" + axes
        if a.ndim != len(dims):
            raise ValueError(f"{name}: shape {a.shape}, expected axes {list(dims)}")
        for axis, n in zip(dims, a.shape):
            if sizes.setdefault(axis, n) != n:
                raise ValueError(
                    f"{name}: axis {axis} has {n}, other fields have {sizes[axis]}")
    sdc_count = arrays["object_metadata.is_sdc"].sum(axis=-1)
    if (sdc_count != 1).any():
        bad = int(np.flatnonzero(sdc_count != 1)[0])
        raise ValueError(
            f"object_metadata.is_sdc: scene {bad} of the batch has {int(sdc_count[bad])} SDCs, expected 1")
    return sizes
