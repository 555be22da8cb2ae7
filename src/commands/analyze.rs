//! `splashlab analyze`: one recording to frames.csv, ejecta.csv, summary.json, overlays, h(t)
//! and review.html.

use crate::cli::AnalyzeArgs;
use indicatif::{ProgressBar, ProgressStyle};
use splashlab::analysis::background::BackgroundSource;
use splashlab::analysis::{analyze_with_progress, output, AnalysisSettings, DropletMaterial};
use splashlab::fsutil::StagedDir;
use splashlab::materials::{Materials, Origin};
use splashlab::physics::AIR_DENSITY_KG_M3;
use splashlab::Error;

/// A progress bar on stderr, hidden with `--quiet`.
pub fn progress_bar(len: usize, quiet: bool, what: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len as u64);
    pb.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} {what} [{{bar:40}}] {{pos}}/{{len}} ({{per_sec}}, {{eta}} left)"
        ))
        .expect("a valid template")
        .progress_chars("=> "),
    );
    pb
}

pub fn run(a: AnalyzeArgs, quiet: bool) -> anyhow::Result<()> {
    let materials = Materials::with_user_file(a.materials.as_deref())?;
    let particle =
        materials.particle_if_named(a.particle.as_deref(), &Origin::Option("--particle".into()))?;
    let liquid = materials.liquid_if_named(a.liquid.as_deref(), &Origin::Option("--liquid".into()))?;
    if !(a.phi > 0.0 && a.phi < 1.0) {
        return Err(Error::usage(
            "--phi",
            format!("expected a packing fraction between 0 and 1, got {}", a.phi),
        )
        .into());
    }
    // A drop of grains alone has air between them; a drop of liquid alone has no grains.
    let droplet = match (&particle, &liquid) {
        (None, None) => None,
        (p, l) => Some(DropletMaterial {
            packing_fraction: if p.is_some() { a.phi } else { 0.0 },
            particle_density_kg_m3: p.as_ref().map_or(0.0, |p| p.density_kg_m3),
            liquid_density_kg_m3: l.as_ref().map_or(AIR_DENSITY_KG_M3, |l| l.density_kg_m3),
            radius_m: a.drop_radius_m,
        }),
    };
    let mut source = splashlab::video::open(&a.video)?;
    let background = match (&a.background, &a.background_frames) {
        (Some(file), _) => BackgroundSource::File(file.clone()),
        (None, Some(text)) => {
            let r = super::parse_frame_range(text, source.len(), "--background-frames")?;
            BackgroundSource::Frames { start: r.start, end: r.end }
        }
        (None, None) => BackgroundSource::Auto,
    };
    let settings = AnalysisSettings {
        view: a.view,
        roi: a.roi,
        background,
        um_per_px: a.scale_um_per_px,
        fps: a.fps,
        plate_row: a.plate_row,
        threshold: a.threshold,
        centroid: a.centroid,
        droplet,
        ..AnalysisSettings::default()
    };
    // Refused now, before the work, if --out is a folder this command must not replace.
    let staged = StagedDir::replacing(&a.out, "summary.json", &[&a.video])?;
    let pb = progress_bar(source.len(), quiet, "analysing");
    let analysis =
        analyze_with_progress(source.as_mut(), &settings, &mut |done, _| pb.set_position(done as u64))
            .map_err(|e| e.naming_flags(&[("fps", "--fps")]))?;
    pb.finish_and_clear();
    output::write_all(&analysis, source.as_mut(), staged.path(), a.overlay_every)?;
    let dest = staged.commit()?;
    let s = analysis.summary();
    let opt = |v: Option<f64>, scale: f64, unit: &str| {
        v.map(|v| format!("{:.4} {unit}", v * scale)).unwrap_or("n/a".into())
    };
    println!("{}: {} frames at {} frames/s, {} view", a.video.display(), s.frames, s.fps, s.view);
    println!(
        "  impact frame {}, U = {} ± {}",
        s.impact_frame.map(|k| k.to_string()).unwrap_or("n/a".into()),
        opt(s.impact_speed_m_s, 1.0, "m/s"),
        opt(s.impact_speed_err_m_s, 1.0, "m/s")
    );
    let word = |v: Option<bool>| match v {
        Some(true) => "yes",
        Some(false) => "no",
        None => "unknown",
    };
    let lower_bound =
        if s.rising_at_end == Some(true) { " (a lower bound: the film ends while it rises)" } else { "" };
    println!(
        "  max rise {}, E_p/E_k {}{lower_bound}, bounced {}, detached {}",
        opt(s.max_rise_m, 1e3, "mm"),
        s.ep_over_ek.map(|v| format!("{v:.4}")).unwrap_or("n/a".into()),
        word(s.bounced),
        word(s.detached)
    );
    println!("  splashed {} ({} ejected)", super::yes_no(s.splashed), s.ejected_count);
    for line in splashlab::analysis::metrics::human_lines(&s) {
        println!("  {line}");
    }
    println!("  background: {} ({} frames)", s.background_method.replace('_', " "), s.background_frames);
    for w in &s.warnings {
        eprintln!("warning: {}", super::naming_flags_in(w));
    }
    if !quiet {
        eprintln!("wrote {}", dest.display());
    }
    Ok(())
}
