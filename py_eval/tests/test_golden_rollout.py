"""The Python half against vectors the real Waymax computed through its own dataloader.

The golden file's `inputs` are a Waymax SimulatorState; rebuilt as py_eval arrays and
rolled out by BatchRollout with the file's smooth and bad SDC actions, the SDC pose and
metrics must equal the file's (Waymax on the same state, the same machine class), and a
batch of two must equal two batches of one. Skips without Waymax or the shared data.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jax")
pytest.importorskip("waymax")

from py_eval.rollout import BatchRollout  # noqa: E402

SHARED = Path(os.environ.get("WOMD_SHARED", Path(__file__).resolve().parents[2] / ".." / "shared"))
GOLDEN = SHARED / "golden" / "womd_example_log.json"


def arrays_of(inputs, batch=1):
    o, r, t = inputs["objects"], inputs["roadgraph"], inputs["traffic_lights"]
    f32 = lambda v: np.asarray(v, np.float32)
    i32 = lambda v: np.asarray(v, np.int32)
    b = lambda v: np.asarray(v, bool)
    one = {
        **{f"log_trajectory.{k}": f32(o[k]) for k in
           ("x", "y", "z", "vel_x", "vel_y", "yaw", "length", "width", "height")},
        "log_trajectory.valid": b(o["valid"]),
        "log_trajectory.timestamp_micros": i32(o["timestamp_micros"]),
        "object_metadata.ids": i32(o["id"]),
        "object_metadata.object_types": i32(o["object_type"]),
        **{f"object_metadata.{k}": b(o[k]) for k in
           ("is_sdc", "is_modeled", "is_valid", "objects_of_interest")},
        **{f"roadgraph_points.{k}": f32(r[k]) for k in ("x", "y", "z", "dir_x", "dir_y", "dir_z")},
        "roadgraph_points.types": i32(r["type"]),
        "roadgraph_points.ids": i32(r["id"]),
        "roadgraph_points.valid": b(r["valid"]),
        "log_traffic_light.x": f32(t["stop_x"]),
        "log_traffic_light.y": f32(t["stop_y"]),
        "log_traffic_light.z": f32(t["stop_z"]),
        "log_traffic_light.state": i32(t["state"]),
        "log_traffic_light.lane_ids": i32(t["lane_id"]),
        "log_traffic_light.valid": b(t["valid"]),
    }
    return {k: np.ascontiguousarray(np.stack([v] * batch)) for k, v in one.items()}


@pytest.fixture(scope="module")
def golden():
    if not GOLDEN.exists():
        pytest.skip(f"golden file not found at {GOLDEN}")
    return json.loads(GOLDEN.read_text())


METRICS = ("log_divergence", "overlap", "offroad", "kinematic_infeasibility")


def run(inputs, actions, batch):
    r = BatchRollout(arrays_of(inputs, batch), METRICS, True)
    sdc = inputs["objects"]["sdc_index"]
    first = r.reset()
    assert first["timestep"].tolist() == [10] * batch
    steps = []
    for a, k in zip(actions["accel"], actions["curvature"]):
        out = r.step(np.tile(np.asarray([[a, k]], np.float32), (batch, 1)))
        steps.append({key: v[:, sdc] if v.ndim == 2 else v for key, v in out.items()})
    return first, steps


@pytest.mark.parametrize("name", ["smooth", "bad"])
def test_sdc_rollout_matches_golden(golden, name):
    inputs = golden["inputs"]
    expected = golden["expected"]["rollouts"][name]["steps"]
    _, steps = run(inputs, inputs["rollout_actions"][name], batch=2)
    assert len(steps) == 80
    for k, s in enumerate(steps):
        assert s["timestep"].tolist() == [expected["timestep"][k]] * 2
        # The golden README's rollout tolerances: 1e-3 m (and m/s), 1e-4 rad. A vmapped,
        # batched compilation rounds float32 differently from Waymax's unbatched one.
        for f, tol in (("x", 1e-3), ("y", 1e-3), ("yaw", 1e-4), ("vel_x", 1e-3), ("vel_y", 1e-3)):
            np.testing.assert_allclose(s[f], expected[f][k], rtol=0, atol=tol, err_msg=f"{f} step {k}")
        for m in ("overlap", "offroad", "kinematic_infeasibility"):
            assert s[f"{m}.value"].tolist() == [expected[m][k]] * 2, f"{m} step {k}"
            assert s[f"{m}.valid"].tolist() == [expected[f"{m}_valid"][k]] * 2
        np.testing.assert_allclose(s["log_divergence.value"], expected["log_divergence"][k], atol=1e-3)
