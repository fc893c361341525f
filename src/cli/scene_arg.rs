//! The SCENE argument of `fpz solve`, `check` and `calibrate`: a scene file (TOML) or the name
//! of a built-in scene.

use fpz::error::{Error, Result};
use fpz::scene::{Scene, SceneKind};
use std::path::Path;

/// The scene named by `arg` (default `builtin:cn5-1`).
pub fn load_scene(arg: Option<&str>) -> Result<Scene> {
    let here = Path::new(".");
    match arg.unwrap_or("builtin:cn5-1") {
        "builtin:cn5-1" => Scene::parse(fpz::scene::CN5_1, "builtin:cn5-1", here),
        "builtin:cn5-1-elastic" => {
            Scene::parse(fpz::scene::CN5_1_ELASTIC, "builtin:cn5-1-elastic", here)
        }
        s if s.starts_with("builtin:") => Err(Error::input(format!(
            "unknown built-in scene '{s}'; built-in scenes: builtin:cn5-1, builtin:cn5-1-elastic"
        ))),
        path => Scene::load(Path::new(path)),
    }
}

/// The scene named by `arg`, of either kind: a file with a `[particles]` table is a particle
/// scene (`fpz solve` and `fpz check` take both kinds).
pub fn load_any_scene(arg: Option<&str>) -> Result<SceneKind> {
    match arg {
        Some(path) if !path.starts_with("builtin:") => SceneKind::load(Path::new(path)),
        _ => load_scene(arg).map(|s| SceneKind::Continuum(Box::new(s))),
    }
}
