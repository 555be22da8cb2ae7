//! The onset measurement's splash rule (`sweep::splash_rule`): a stricter rule than the paper's
//! one particle calls fewer runs splashes, so the same runs give a higher onset, and a rule read
//! from a calibration file reaches the measurement.

use splashlab::sweep::onset::{measure, Executor, OnsetRequest, WeberKnob};
use splashlab::sweep::plan::{spaced, Spacing};
use splashlab::sweep::splash_rule::SplashRule;
use splashlab::sweep::synthetic::{example_scene_text, SyntheticRunner};
use splashlab::sweep::Model;
use std::collections::BTreeMap;

fn onset_with(
    rule: SplashRule,
    dir: &std::path::Path,
    scene: &std::path::Path,
) -> splashlab::sweep::onset::OnsetResult {
    let request = OnsetRequest {
        model: Model::Synthetic,
        scene: scene.to_path_buf(),
        seed_path: "run.seed".into(),
        fixed: BTreeMap::new(),
        knob: WeberKnob::SurfaceTension,
        knob_path: "liquid.surface_tension_n_m".into(),
        we_p: spaced(8.0, 20.0, 13, Spacing::Linear),
        seeds: (1..=12).collect(),
        splash: rule,
    };
    measure(dir, &request, &SyntheticRunner, &Executor::Local { jobs: Some(2) }, scene).unwrap()
}

#[test]
fn a_stricter_splash_rule_raises_the_onset_of_the_same_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, example_scene_text(1.0, 0.0, 2.8, 0.3)).unwrap();
    // The synthetic model's runs eject 1 + ⌊10 (p − u)⌋ particles when they splash (p the splash
    // probability, u the run's draw): four or more only well above its onset at 14.
    let paper = onset_with(SplashRule::default(), &tmp.path().join("one"), &scene);
    let four = onset_with(
        SplashRule { min_ejected: 4, min_ejected_fraction: 0.0 },
        &tmp.path().join("four"),
        &scene,
    );
    assert!(paper.onset.we_p_low < 14.0 && 14.0 < paper.onset.we_p_high, "{:?}", paper.onset);
    assert!(four.onset.we_p > paper.onset.we_p + 0.5, "paper {:?}, four {:?}", paper.onset, four.onset);
    let (a, b): (usize, usize) =
        (paper.points.iter().map(|p| p.splashes).sum(), four.points.iter().map(|p| p.splashes).sum());
    assert!(b < a, "fewer splashes under the stricter rule: {b} vs {a}");
}

#[test]
fn a_calibration_file_carries_its_splash_rule_and_refuses_a_bad_one() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, example_scene_text(1.0, 0.0, 2.8, 0.3)).unwrap();
    let file = |splash: &str| {
        format!(
            "scene = \"scene.toml\"\nmodel = \"synthetic\"\nparticle_weber = {{ from = 8.0, to = 20.0, count = 4 }}\n\
             seeds = {{ count = 2 }}\n{splash}\n"
        )
    };
    let path = tmp.path().join("cal.toml");
    std::fs::write(&path, file("splash = { min_ejected_fraction = 0.01 }")).unwrap();
    let cal = splashlab::calibrate::Calibration::load(&path, &SyntheticRunner).unwrap();
    let request = cal.onset_request(0, 2.0, 0.3, &cal.seeds);
    assert_eq!(request.splash, SplashRule { min_ejected: 1, min_ejected_fraction: 0.01 });
    std::fs::write(&path, file("")).unwrap();
    let cal = splashlab::calibrate::Calibration::load(&path, &SyntheticRunner).unwrap();
    assert_eq!(cal.onset_request(0, 2.0, 0.3, &cal.seeds).splash, SplashRule::default());
    std::fs::write(&path, file("splash = { min_ejected_fraction = 1.5 }")).unwrap();
    let err = splashlab::calibrate::Calibration::load(&path, &SyntheticRunner).unwrap_err().to_string();
    assert!(err.contains("splash.min_ejected_fraction"), "{err}");
}
