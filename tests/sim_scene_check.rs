//! `splashlab check`: good scenes resolve, and each validation rule rejects a bad file with exit
//! status 2 and a message naming the file and the field.

use assert_cmd::Command;
use predicates::prelude::*;
use std::path::PathBuf;

const BASE: &str = r#"
dimensions = 3
effects = "auto"

[particle]
name = "P2"

[liquid]
name = "glycerol-85wt"

[drop]
shape = "sphere"
diameter_m = 2e-3
packing_fraction = 0.59
impact_speed_m_s = 1.0

[wall]
beta = 0.5

[run]
duration_t0 = 5
"#;

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn splashlab() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

#[test]
fn shipped_scenes_resolve_and_say_which_effects_are_on() {
    let scenes = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    for (file, on, off) in [
        ("dry-3d.toml", "dry_restitution  on", "lubrication      off  auto: no liquid"),
        ("wet-3d.toml", "lubrication      on", "dry_restitution  off"),
        ("bounce-2d.toml", "lubrication      on", "capillary        off  auto: σ = 0"),
        ("restitution.toml", "lubrication      on", "gravity          off"),
    ] {
        splashlab()
            .arg("check")
            .arg(scenes.join(file))
            .assert()
            .success()
            .stdout(predicate::str::contains(on).and(predicate::str::contains(off)))
            .stdout(predicate::str::contains("limited by hertz"));
    }
}

#[test]
fn check_says_how_the_drag_is_integrated_only_where_there_is_one() {
    let scenes = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let wet = scenes.join("wet-3d.toml");
    let line = "drag: each pair's own to load 0.25, corrected to 2, solved above; after the half kick";
    splashlab().arg("check").arg(&wet).assert().success().stdout(predicate::str::contains(line));
    splashlab()
        .args(["check", "--set", "numerics.drag_after_kick=false", "--set", "numerics.explicit_drag_limit=0"])
        .arg(&wet)
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "own to load 0, corrected to 2, solved above; before the half kick",
        ));
    splashlab()
        .arg("check")
        .arg(scenes.join("dry-3d.toml"))
        .assert()
        .success()
        .stdout(predicate::str::contains("drag:").not());
}

#[test]
fn base_scene_is_valid_and_json_has_dt() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "ok.toml", BASE);
    let out = splashlab().arg("check").arg(&p).arg("--json").assert().success().get_output().stdout.clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert!(v["dt_s"].as_f64().unwrap() > 0.0);
    assert_eq!(v["limiting_effect"], "hertz");
}

#[test]
fn set_overrides_a_field_and_is_checked_too() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "ok.toml", BASE);
    splashlab()
        .args(["check", p.to_str().unwrap(), "--set", "drop.impact_speed_m_s=2.5"])
        .assert()
        .success()
        .stdout(predicate::str::contains("U₀ = 2.5 m/s"));
    splashlab()
        .args(["check", p.to_str().unwrap(), "--set", "wall.beta=3"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("wall.beta"));
}

/// Each rule: (what to replace in BASE, its replacement, the field the message must name).
const RULES: &[(&str, &str, &str)] = &[
    ("dimensions = 3", "dimensions = 4", "dimensions"),
    // The 2D lubrication law is a 2D setting, and one of two words.
    ("dimensions = 3", "dimensions = 3\nlubrication_2d = \"sphere\"", "lubrication_2d"),
    ("dimensions = 3", "dimensions = 2\nlubrication_2d = \"cylindrical\"", "unknown variant `cylindrical`"),
    ("effects = \"auto\"", "effects = \"some\"", "effects"),
    ("effects = \"auto\"", "effects = [\"hertz\", \"magnetism\"]", "effects[1]"),
    ("effects = \"auto\"", "effects = [\"lubrication\"]", "effects"),
    ("effects = \"auto\"", "effects = [\"hertz\", \"hertz\"]", "effects[1]"),
    // Capillary bridges need surface tension.
    (
        "effects = \"auto\"\n\n[particle]\nname = \"P2\"\n\n[liquid]\nname = \"glycerol-85wt\"",
        "effects = [\"hertz\", \"capillary\"]\n[particle]\nname = \"P2\"\n[liquid]\nname = \"glycerol-85wt\"\nsurface_tension_n_m = 0.0",
        "effects[1]",
    ),
    ("name = \"P2\"", "name = \"P9\"", "particle.name"),
    ("name = \"P2\"", "radius_m = -1e-4\ndensity_kg_m3 = 3000\nyoungs_modulus_pa = 5e7", "particle.radius_m"),
    ("name = \"P2\"", "radius_m = 1e-4\ndensity_kg_m3 = 3000", "particle.youngs_modulus_pa"),
    ("name = \"P2\"", "name = \"P2\"\nradius_spread_m = 9e-5", "particle.radius_spread_m"),
    ("name = \"P2\"", "name = \"P2\"\ndensity_kg_m3 = 0", "particle.density_kg_m3"),
    ("name = \"P2\"", "name = \"P2\"\nyoungs_modulus_pa = -5", "particle.youngs_modulus_pa"),
    ("name = \"P2\"", "name = \"P2\"\nroughness_over_radius = 0", "particle.roughness_over_radius"),
    ("name = \"P2\"", "name = \"P2\"\ncolour = \"red\"", "colour"),
    ("name = \"glycerol-85wt\"", "name = \"honey\"", "liquid.name"),
    ("name = \"glycerol-85wt\"", "name = \"water\"\nviscosity_pa_s = -1", "liquid.viscosity_pa_s"),
    ("name = \"glycerol-85wt\"", "name = \"water\"\nviscosity_pa_s = 1\nstokes = 2", "liquid.stokes"),
    ("name = \"glycerol-85wt\"", "stokes = 0\nsurface_tension_n_m = 0", "liquid.stokes"),
    (
        "name = \"glycerol-85wt\"",
        "name = \"water\"\nsurface_tension_n_m = -0.1",
        "liquid.surface_tension_n_m",
    ),
    ("name = \"glycerol-85wt\"", "viscosity_pa_s = 1", "liquid.surface_tension_n_m"),
    ("name = \"glycerol-85wt\"", "name = \"water\"\ndensity_kg_m3 = 0", "liquid.density_kg_m3"),
    (
        "shape = \"sphere\"",
        "shape = \"cube\"",
        "line 12, column 9: drop.shape: unknown variant `cube`, expected one of `sphere`",
    ),
    ("shape = \"sphere\"", "shape = \"disc\"", "drop.shape"),
    ("diameter_m = 2e-3", "diameter_m = -2e-3", "drop.diameter_m"),
    ("diameter_m = 2e-3", "diameter_m = 2e-4", "drop.diameter_m"),
    ("diameter_m = 2e-3", "", "drop.diameter_m"),
    ("diameter_m = 2e-3", "diameter_m = 2e-3\nparticle_count = 100", "drop.particle_count"),
    ("diameter_m = 2e-3", "particle_count = 1", "drop.particle_count"),
    ("diameter_m = 2e-3", "diameter_m = 2e-3\ntip_height_m = 1e-3", "drop.tip_height_m"),
    ("packing_fraction = 0.59", "packing_fraction = 0.7", "drop.packing_fraction"),
    ("packing_fraction = 0.59", "packing_fraction = 0", "drop.packing_fraction"),
    ("impact_speed_m_s = 1.0", "impact_speed_m_s = 0.0", "drop.impact_speed_m_s"),
    ("impact_speed_m_s = 1.0", "impact_speed_m_s = nan", "drop.impact_speed_m_s"),
    ("impact_speed_m_s = 1.0", "impact_speed_m_s = inf", "drop.impact_speed_m_s"),
    ("impact_speed_m_s = 1.0", "impact_speed_m_s = 1.0\ninitial_gap_over_radius = -1", "drop.initial_gap_over_radius"),
    ("beta = 0.5", "beta = 1.5", "wall.beta"),
    ("beta = 0.5", "beta = -0.1", "wall.beta"),
    ("[run]", "gravity_m_s2 = -9.8\n[run]", "gravity_m_s2"),
    ("[run]", "[dry_limit]\nrestitution = 1.2\n[run]", "dry_limit.restitution"),
    ("[run]", "[capillary]\ns_c_over_r = 0\n[run]", "capillary.s_c_over_r"),
    ("[run]", "[capillary]\nalpha = -1\n[run]", "capillary.alpha"),
    ("[run]", "[capillary]\nsurface_interval_steps = 0\n[run]", "capillary.surface_interval_steps"),
    ("[run]", "[numerics]\nsteps_per_contact = 2\n[run]", "numerics.steps_per_contact"),
    ("[run]", "[numerics]\nneighbour_skin_over_radius = 0\n[run]", "numerics.neighbour_skin_over_radius"),
    (
        "[run]",
        "[numerics]\nlubrication_cutoff_over_radius = -1\n[run]",
        "numerics.lubrication_cutoff_over_radius",
    ),
    ("[run]", "[numerics]\nsolver_tolerance = 0\n[run]", "numerics.solver_tolerance"),
    ("[run]", "[numerics]\nsolver_max_iterations = 0\n[run]", "numerics.solver_max_iterations"),
    ("[run]", "[numerics]\nexplicit_drag_limit = 2\n[run]", "numerics.explicit_drag_limit"),
    ("[run]", "[numerics]\ncorrected_drag_limit = 2.5\n[run]", "numerics.corrected_drag_limit"),
    (
        "[run]",
        "[numerics]\nclosing_speed_over_impact_speed = 0.5\n[run]",
        "numerics.closing_speed_over_impact_speed",
    ),
    ("duration_t0 = 5", "duration_t0 = -5", "run.duration_t0"),
    ("duration_t0 = 5", "duration_t0 = 5\nduration_s = 1", "run.duration_s"),
    ("duration_t0 = 5", "duration_t0 = 5\noutput_interval_t0 = 0", "run.output_interval_t0"),
    ("duration_t0 = 5", "duration_t0 = 5\nsnapshot_interval_t0 = -1", "run.snapshot_interval_t0"),
    (
        "duration_t0 = 5",
        "duration_t0 = 5\nseed = -1",
        "line 22, column 8: run.seed: expected a whole number ≥ 0, got the whole number -1",
    ),
    // Type errors name the dotted field and what it expects.
    (
        "diameter_m = 2e-3",
        "diameter_m = \"big\"",
        "line 13, column 14: drop.diameter_m: expected a number, got the string \"big\"",
    ),
    ("impact_speed_m_s = 1.0", "impact_speed_m_s = true", "drop.impact_speed_m_s: expected a number, got true"),
    ("diameter_m = 2e-3", "particle_count = 2.5", "drop.particle_count: expected a whole number ≥ 0, got the number 2.5"),
    ("shape = \"sphere\"", "shape = 5", "drop.shape: expected one of its names, as a string"),
    ("beta = 0.5", "beta = [0.5]", "wall.beta: expected a number, got a list"),
    ("dimensions = 3", "dimensions = 3\ndry_limit = 3", "dry_limit: expected a table, got the whole number 3"),
    ("duration_t0 = 5", "duration_t0 = 5\nseed = \"one\"", "run.seed: expected a whole number ≥ 0, got the string \"one\""),
    ("[run]", "[numerics]\ndrag_after_kick = \"yes\"\n[run]", "numerics.drag_after_kick: expected true or false, got the string \"yes\""),
    ("name = \"P2\"", "name = 2", "particle.name: expected a string, got the whole number 2"),
    // The untagged enum says which forms it accepts.
    ("effects = \"auto\"", "effects = 3", "effects: expected \"auto\" or a list of effect names"),
    ("effects = \"auto\"", "effects = { hertz = true }", "effects: expected \"auto\" or a list of effect names"),
];

#[test]
fn each_validation_rule_rejects_with_status_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (from, to, field)) in RULES.iter().enumerate() {
        assert!(BASE.contains(from), "rule {i}: base lacks {from}");
        let text = BASE.replacen(from, to, 1);
        let name = format!("bad{i}.toml");
        let p = write(&dir, &name, &text);
        let out = splashlab().arg("check").arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "rule {i} ({to}): status {:?}, stderr {err}", out.status);
        assert!(
            err.contains(field) && err.contains(&name),
            "rule {i} ({to}): message lacks `{field}`: {err}"
        );
    }
}

#[test]
fn missing_scene_file_is_bad_input() {
    splashlab().args(["check", "/nonexistent/scene.toml"]).assert().code(2);
}

/// Scenes that cannot run: (override, the field the message must name, whether `--allow-huge`
/// lets it through). The machine's limits can be lifted; the model's cannot.
const REFUSED: &[(&str, &str, bool)] = &[
    // About 2.8e10 particles: terabytes of memory.
    ("drop.diameter_m=1", "drop.diameter_m", true),
    // About 5e11 steps: 920 days on 2 threads (the rule scales with the machine's threads: this
    // row is checked on machines with up to 32), and 5e13 steps, centuries, on any machine.
    ("run.duration_t0=1e9", "run.duration_t0", true),
    ("run.duration_t0=1e11", "run.duration_t0", true),
    // Past 2^52 steps the time stops advancing.
    ("run.duration_t0=1e308", "run.duration_t0", false),
    // Stiffer than any solid (and 1.8e13 steps).
    ("particle.youngs_modulus_pa=1e30", "particle.youngs_modulus_pa", false),
    // A drag the solve cannot converge in double precision.
    ("liquid.viscosity_pa_s=1e30", "liquid.viscosity_pa_s", false),
    // Contacts overlapping far beyond the Hertz law (and a step 725 times the run).
    ("drop.impact_speed_m_s=1e9", "drop.impact_speed_m_s", false),
    // Denser than any solid (and a step of hours).
    ("particle.density_kg_m3=1e30", "particle.density_kg_m3", false),
    // A run shorter than one step.
    ("run.duration_t0=1e-6", "run.duration_t0", false),
];

#[test]
fn scenes_that_cannot_run_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "base.toml", BASE);
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    for (set, field, liftable) in REFUSED {
        if *set == "run.duration_t0=1e9" && threads > 32 {
            eprintln!("skipping {set}: this machine's {threads} threads would run it within 30 days");
            continue;
        }
        let out = splashlab().arg("check").arg(&p).args(["--set", set]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(&format!("base.toml: {field}:")), "{set}: message lacks `{field}`: {err}");
        let lifted = splashlab().arg("check").arg(&p).args(["--set", set, "--allow-huge"]).output().unwrap();
        assert_eq!(lifted.status.success(), *liftable, "{set} with --allow-huge: {lifted:?}");
    }
    // The scene field does what the flag does, and the estimate is printed.
    splashlab()
        .arg("check")
        .arg(&p)
        .args(["--set", "drop.diameter_m=1", "--set", "run.allow_huge=true"])
        .assert()
        .success()
        .stdout(predicate::str::contains("cost       about 2").and(predicate::str::contains("TB")));
}

#[test]
fn simulate_refuses_what_check_refuses_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "base.toml", BASE);
    let out = dir.path().join("run");
    splashlab()
        .arg("simulate")
        .arg(&p)
        .args(["--set", "drop.diameter_m=1", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("drop.diameter_m").and(predicate::str::contains("--allow-huge")));
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "only the scene");
}

#[test]
fn a_scene_given_to_the_wrong_command_says_which_command_takes_it() {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&std::ffi::OsStr]| {
        let o = assert_cmd::Command::cargo_bin("splashlab").unwrap().args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let camera = scenes.join("synth-bounce-side.toml");
    for cmd in ["check", "simulate"] {
        let out = dir.path().join(cmd);
        let mut args = vec![cmd.as_ref(), camera.as_os_str()];
        if cmd == "simulate" {
            args.extend(["--out".as_ref(), out.as_os_str()]);
        }
        let err = run(&args);
        assert!(err.contains("synthetic-camera scene") && err.contains("splashlab synth"), "{cmd}: {err}");
        assert!(!err.contains("unknown field"), "{err}");
        assert!(!out.exists());
    }
    let particles = scenes.join("dry-3d.toml");
    let out = dir.path().join("synth");
    let err = run(&["synth".as_ref(), particles.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(err.contains("particle-simulation scene") && err.contains("splashlab simulate"), "{err}");
    assert!(!out.exists());
    // A real mistake in a scene of the right kind keeps its own message.
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&particles).unwrap().replace("[drop]", "[drop]\nspeeed_m_s = 1"),
    )
    .unwrap();
    let err = run(&["check".as_ref(), bad.as_os_str()]);
    assert!(err.contains("speeed_m_s"), "{err}");
}

#[test]
fn the_old_speed_field_loads_with_a_warning_naming_the_new_one() {
    let dir = tempfile::tempdir().unwrap();
    let new = write(&dir, "new.toml", BASE);
    let old = write(&dir, "old.toml", &BASE.replace("impact_speed_m_s = 1.0", "speed_m_s = 1.0"));
    let json = |p: &std::path::Path, extra: &[&str]| {
        let out = splashlab().arg("check").arg(p).arg("--json").args(extra).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("source");
        let notes = o.remove("notes");
        (v, notes, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (want, no_notes, quiet) = json(&new, &[]);
    assert!(no_notes.is_none() && !quiet.contains("old name"), "{quiet}");
    let (got, notes, stderr) = json(&old, &[]);
    assert_eq!(got, want, "the old name reads as the new");
    assert!(
        stderr.contains("warning: ")
            && stderr.contains("old.toml: drop.speed_m_s is an old name: read as drop.impact_speed_m_s"),
        "{stderr}"
    );
    assert!(notes.is_some());
    // On the command line, an override under the old name is named as --set.
    let (got, _, stderr) = json(&new, &["--set", "drop.speed_m_s=2"]);
    assert_eq!(got["drop"]["impact_speed_m_s"], 2.0);
    assert!(
        stderr.contains("--set drop.speed_m_s is an old name: read as drop.impact_speed_m_s"),
        "{stderr}"
    );
    // Both names in one file: refused, naming both.
    let both = write(
        &dir,
        "both.toml",
        &BASE.replace("impact_speed_m_s = 1.0", "impact_speed_m_s = 1.0\nspeed_m_s = 2.0"),
    );
    splashlab().arg("check").arg(&both).assert().code(2).stderr(predicate::str::contains(
        "drop.speed_m_s: is the old name of drop.impact_speed_m_s, which the file also gives",
    ));
    // A library message about an override says "override"; the command says --set.
    splashlab()
        .arg("check")
        .arg(&new)
        .args(["--set", "drop.impact_speed_m_s=true"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("expected a number, got true (given with --set)"));
}
