//! Pictures of closed-loop episodes, for a researcher to see what a driver did: a looping
//! GIF with one frame per simulated step ([`animation`]) and a PNG filmstrip
//! ([`filmstrip`]), for one driver or several compared side by side on the same scenario.
//!
//! Input: kept [`eval::Rollout`]s of one scenario (the simulated trajectory, the scene, the
//! map and both protocols' per-step flags). Each frame draws the map (lanes, road lines,
//! road edges, crosswalks), signals in their state, every valid object's box, the SDC in its
//! panel's colour with its path so far, the logged SDC as a green outline ("ghost") and its
//! logged path, the generator's event actor ringed where one is given, the object the SDC
//! collides with and the SDC while off the road outlined, banners on flagged steps, a step
//! counter, and the episode's metrics under each panel.
//!
//! Drawing is in a fixed 32-colour palette on a software raster ([`canvas`], [`text`]), the
//! map once per episode; a GIF frame stores only what changed since the previous one.

#![warn(missing_docs)]

pub mod animation;
pub mod canvas;
pub mod decode;
pub mod episode;
pub mod error;
pub mod filmstrip;
pub mod palette;
pub mod text;

pub use animation::{write_gif, GifSummary};
pub use episode::{Episode, Options, Panel};
pub use error::{RenderError, Result};
pub use filmstrip::{default_steps, write_filmstrip};

/// The scene index of the synthetic generator's event actor in `scenario`: its first track
/// to predict, which the generator marks difficulty 2 ([`womd::Scenario::tracks_to_predict`]).
/// Meaningful only for a scenario its labels say holds an event; real WOMD scenes also mark
/// tracks difficulty 2, for other reasons.
pub fn event_actor(scenario: &womd::Scenario, scene: &sim::state::Scene) -> Option<usize> {
    let first = scenario.tracks_to_predict.first()?;
    if first.difficulty != 2 {
        return None;
    }
    let track_id = *scenario.objects.id.get(first.track_index)?;
    scene
        .metadata
        .id
        .iter()
        .zip(&scene.metadata.is_valid)
        .position(|(&id, &valid)| valid && id == track_id)
}
