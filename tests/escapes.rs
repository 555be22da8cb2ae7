//! The escape diagnostic (`sim::escapes`): a small wet drop splashed well above its onset writes
//! one `escapes.csv` row per particle the splash rule ejects, and `summary.json`'s tally counts
//! the same particles.

use splashlab::config::Override;
use splashlab::sim::{run_scene_file, RunOptions};

const SPLASH: &str = r#"
dimensions = 3
effects = ["hertz", "lubrication", "gravity", "capillary"]
[particle]
name = "P2"
[liquid]
name = "water"
[drop]
shape = "sphere"
diameter_m = 1.6e-3
packing_fraction = 0.59
impact_speed_m_s = 2.0
[capillary]
alpha = 2.9
s_c_over_r = 0.3
[run]
duration_t0 = 8
snapshot_interval_t0 = 0
seed = 1
"#;

fn cell<'a>(row: &'a csv::StringRecord, header: &csv::StringRecord, name: &str) -> &'a str {
    let k = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    &row[k]
}

#[test]
fn escapes_list_every_ejected_particle_and_the_tally_counts_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, SPLASH).unwrap();
    let out = dir.path().join("run");
    let no: Vec<Override> = Vec::new();
    let s = run_scene_file(&path, &no, &out, &RunOptions { threads: Some(1), ..Default::default() }).unwrap();
    assert!(s.ejected_count >= 5, "a splash to look at: {} ejected", s.ejected_count);
    assert_eq!(s.escapes.ejected, s.ejected_count);
    let mut reader = csv::Reader::from_path(out.join("escapes.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), s.ejected_count);
    let end_t0 = s.duration_s / s.t0_s;
    let mut last_left = f64::NEG_INFINITY;
    let mut interior = 0;
    let mut unbridged = 0;
    for row in &rows {
        let num = |name: &str| cell(row, &header, name).parse::<f64>().unwrap();
        let left = num("left_t0");
        assert!(left >= last_left, "sorted by the time they left");
        last_left = left;
        assert!(left > 0.0 && left <= end_t0 + 1e-9, "left at {left} t0 of {end_t0}");
        assert!(num("last_in_drop_t0") < left, "seen in the drop before it left");
        assert!(num("initial_depth_over_r") >= 0.0);
        // Outside the main cluster: farther than the rule's 0.3 mean radii from all of it
        // (in this particle's radius, within the packing's ±16 % size spread).
        assert!(num("gap_to_drop_over_r") > 0.3 * 0.84, "{row:?}");
        assert!(num("speed_over_u0") > 0.0);
        interior += (cell(row, &header, "surface_at_start") == "false") as usize;
        unbridged += (num("bridges_when_last_in_drop") == 0.0) as usize;
    }
    assert_eq!(interior, s.escapes.interior_at_start);
    assert_eq!(unbridged, s.escapes.unbridged_when_last_in_drop);
    assert!(s.escapes.interior_at_start <= s.ejected_count);
}
