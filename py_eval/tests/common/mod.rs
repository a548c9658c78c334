//! Shared by the bridge tests: the project venv and a tiny scene.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;

use py_eval::PythonChoice;
use sim::convert::{scene_from_scenario, ConvertOptions};
use sim::state::Scene;

/// The project's `.venv` (scripts/setup.sh makes it; it has numpy and no Waymax).
pub fn project_venv() -> PythonChoice {
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv");
    assert!(
        venv.join("pyvenv.cfg").is_file(),
        "{} missing: run `source scripts/setup.sh`",
        venv.display()
    );
    PythonChoice {
        venv: Some(venv),
        chosen_by: "test".into(),
    }
}

/// A two-object synthetic scenario converted with Waymax's padding.
pub fn synthetic_scene() -> Arc<Scene> {
    use features::testing::{Pose, SceneBuilder};
    use womd::ObjectType;
    let mut b = SceneBuilder::new("synthetic-0", 91);
    let states: Vec<Option<Pose>> = (0..91)
        .map(|t| Some((t as f64 * 0.5, 0.0, 0.0, 5.0, 0.0)))
        .collect();
    let sdc = b.object(ObjectType::Vehicle, 4.5, 2.0, states);
    b.static_object(ObjectType::Pedestrian, 0.8, 0.8, (30.0, 5.0, 0.0, 0.0, 0.0));
    b.sdc(sdc);
    Arc::new(scene_from_scenario(&b.build(), &ConvertOptions::default()).unwrap())
}
