//! `splashlab check`: validate a scene and print it resolved.

use crate::cli::CheckArgs;
use splashlab::config::Override;
use splashlab::materials::Materials;
use splashlab::sim::scene::load_scene;

pub fn run(a: CheckArgs) -> anyhow::Result<()> {
    let mut overrides = a.set.iter().map(|s| Override::parse(s)).collect::<splashlab::Result<Vec<_>>>()?;
    if a.allow_huge {
        overrides.push(Override::parse("run.allow_huge=true")?);
    }
    let materials = Materials::with_user_file(a.materials.as_deref())?;
    let scene = load_scene(&a.scene, &overrides, &materials)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&scene)?);
    } else {
        print!("{}", scene.describe());
    }
    Ok(())
}
