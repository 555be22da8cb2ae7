//! Accuracy presets (`numerics.preset`): what each one sets, that explicit numerics fields win
//! over it, that the time step follows, that a run records the preset, and bad names.

use assert_cmd::Command;
use predicates::prelude::PredicateBooleanExt;
use splashlab::config::Override;
use splashlab::sim::preset::Preset;
use splashlab::sim::scene::scene_from_toml;

/// The lubricated 3D drop, smaller (50 particles) and shorter (2 t₀, no snapshots): its `[numerics]`
/// table is what the tests write.
fn scene_text() -> String {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/p2-glycerol-sphere.toml");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// What the tests change in the fixture, as `--set` arguments.
const SMALLER: [&str; 3] = ["drop.particle_count=50", "run.duration_t0=2", "run.snapshot_interval_t0=0"];

fn smaller() -> Vec<Override> {
    SMALLER.iter().map(|s| Override::parse(s).unwrap()).collect()
}

fn with(numerics: &str, sets: &[&str]) -> splashlab::sim::ResolvedScene {
    let text = format!("{}[numerics]\n{numerics}\n", scene_text());
    let mut o = smaller();
    o.extend(sets.iter().map(|s| Override::parse(s).unwrap()));
    scene_from_toml(&text, &o).unwrap()
}

#[test]
fn each_preset_sets_its_bundle_and_the_time_step_follows() {
    let default = with("", &[]);
    assert_eq!(default.numerics.preset, Preset::Default);
    assert_eq!(default.numerics.steps_per_contact, splashlab::physics::DEFAULT_STEPS_PER_CONTACT);
    assert_eq!(default.numerics.solver_tolerance, 1e-6);
    assert_eq!(with("preset = \"default\"", &[]).numerics, default.numerics);
    for p in Preset::ALL {
        let s = with(&format!("preset = \"{}\"", p.name()), &[]);
        assert_eq!(s.numerics.preset, p);
        let v = p.values();
        assert_eq!(
            s.numerics.steps_per_contact,
            v.steps_per_contact.unwrap_or(default.numerics.steps_per_contact)
        );
        assert_eq!(
            s.numerics.solver_tolerance,
            v.solver_tolerance.unwrap_or(default.numerics.solver_tolerance)
        );
        // Everything a preset does not name stays the default.
        assert_eq!(
            s.numerics.lubrication_cutoff_over_radius,
            default.numerics.lubrication_cutoff_over_radius
        );
        assert_eq!(s.numerics.neighbour_skin_over_radius, default.numerics.neighbour_skin_over_radius);
        // The Hertz contact limits dt, so dt scales as 1 / steps per contact.
        assert_eq!(s.limiting_effect, "hertz");
        let want = default.dt_s * default.numerics.steps_per_contact / s.numerics.steps_per_contact;
        assert!((s.dt_s / want - 1.0).abs() < 1e-12, "{}: dt {} vs {want}", p.name(), s.dt_s);
    }
    let fast = with("preset = \"fast\"", &[]);
    let precise = with("preset = \"precise\"", &[]);
    assert!(fast.dt_s > default.dt_s && default.dt_s > precise.dt_s);
}

#[test]
fn explicit_fields_win_over_the_preset_in_the_file_and_with_set() {
    let s = with("preset = \"fast\"\nsteps_per_contact = 30", &[]);
    assert_eq!((s.numerics.steps_per_contact, s.numerics.solver_tolerance), (30.0, 1e-6));
    let s = with("preset = \"precise\"", &["numerics.solver_tolerance=1e-5"]);
    assert_eq!((s.numerics.steps_per_contact, s.numerics.solver_tolerance), (80.0, 1e-5));
    // The preset itself may come from --set, over the file's.
    let s = with("preset = \"precise\"", &["numerics.preset=fast"]);
    assert_eq!(s.numerics.preset, Preset::Fast);
    assert_eq!(s.numerics.steps_per_contact, 20.0);
    // A field the preset sets, given explicitly with the default's value, stays as given.
    let s = with("preset = \"precise\"\nsteps_per_contact = 40", &[]);
    assert_eq!(s.numerics.steps_per_contact, 40.0);
    // Checks apply to the resolved value.
    let e = scene_from_toml(
        &format!("{}[numerics]\npreset = \"fast\"\nsteps_per_contact = 2\n", scene_text()),
        &smaller(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("numerics.steps_per_contact"), "{e}");
}

#[test]
fn a_run_records_its_preset_and_a_bad_name_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, scene_text()).unwrap();
    let out = tmp.path().join("run");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["simulate", "--quiet"])
        .arg(&scene)
        .args(SMALLER.iter().flat_map(|s| ["--set", s]))
        .args(["--set", "numerics.preset=fast", "--out"])
        .arg(&out)
        .assert()
        .success();
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name)).unwrap()).unwrap()
    };
    assert_eq!(read("summary.json")["numerics_preset"], "fast");
    assert_eq!(read("scene.json")["numerics"]["preset"], "fast");
    assert_eq!(read("scene.json")["numerics"]["steps_per_contact"], 20.0);
    // Without a preset the run says "default".
    let out2 = tmp.path().join("run2");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["simulate", "--quiet"])
        .arg(&scene)
        .args(SMALLER.iter().flat_map(|s| ["--set", s]))
        .arg("--out")
        .arg(&out2)
        .assert()
        .success();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["numerics_preset"], "default");

    std::fs::write(&scene, format!("{}[numerics]\npreset = \"quick\"\n", scene_text())).unwrap();
    let out3 = tmp.path().join("run3");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["simulate", "--quiet"])
        .arg(&scene)
        .args(SMALLER.iter().flat_map(|s| ["--set", s]))
        .arg("--out")
        .arg(&out3)
        .assert()
        .code(2)
        .stderr(
            predicates::str::contains("quick").and(predicates::str::contains("`fast`, `default`, `precise`")),
        );
    assert!(!out3.exists());
}
