//! Which command a scene file is for. A camera scene given to `check`, or a particle scene given
//! to `synth`, fails on its first table as an unknown field; this says instead what the file is
//! and which command takes it.

use splashlab::Error;
use std::path::Path;

/// The two kinds of scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneKind {
    /// A synthetic-camera scene (`[camera]`, `[drop]`): `splashlab synth`.
    Camera,
    /// A particle-simulation scene (`[particle]`, `[liquid]`, `[drop]`, ...): `check`, `simulate`.
    Simulation,
}

/// The kind a scene file's top-level tables say, when the file parses as TOML and says one.
pub fn kind_of(path: &Path) -> Option<SceneKind> {
    let table: toml::Table = std::fs::read_to_string(path).ok()?.parse().ok()?;
    if table.contains_key("camera") {
        return Some(SceneKind::Camera);
    }
    let simulation_keys =
        ["particle", "liquid", "dimensions", "effects", "numerics", "wall", "run", "capillary"];
    simulation_keys.iter().any(|k| table.contains_key(*k)).then_some(SceneKind::Simulation)
}

/// `err` from reading `path` as a `wanted` scene, replaced by what the file is and which command
/// takes it when the file is the other kind of scene.
pub fn explain(err: anyhow::Error, path: &Path, wanted: SceneKind) -> anyhow::Error {
    let bad_input = err.downcast_ref::<Error>().is_some_and(Error::is_bad_input);
    match kind_of(path) {
        Some(kind) if bad_input && kind != wanted => {
            let message = match kind {
                SceneKind::Camera => {
                    "this is a synthetic-camera scene (it has a [camera] table): `splashlab synth FILE --out DIR` \
                     films it; `check`, `simulate` and `sweep` take particle scenes such as data/scenes/dry-3d.toml"
                }
                SceneKind::Simulation => {
                    "this is a particle-simulation scene (it has no [camera] table): `splashlab check FILE` and \
                     `splashlab simulate FILE --out DIR` run it (`simulate --render side` films it); `synth` takes \
                     camera scenes such as data/scenes/synth-bounce-side.toml"
                }
            };
            Error::input(path, "file", message).into()
        }
        _ => err,
    }
}
