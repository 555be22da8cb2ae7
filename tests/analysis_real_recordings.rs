//! The analysis on real published recordings (`../shared/data/real/low-weber-rebound/`, two
//! MIT-licensed supplemental movies: several drops per frame, labels, a scale bar, a reflecting
//! slide, held stills), drop by drop through `--roi`, against the values measured independently
//! in `fixtures/real/low-weber-rebound/reference.csv` (a separate script and checks by eye; its
//! README says how each was obtained). Skips, saying so, where `../shared` is absent.

use splashlab::analysis::background::BackgroundSource;
use splashlab::analysis::{analyze, AnalysisSettings, Roi, View};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn real_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real/low-weber-rebound");
    if d.join("movie5.gif").exists() {
        Some(d)
    } else {
        eprintln!("skipped: {} is absent (the real recordings live in ../shared)", d.display());
        None
    }
}

fn reference() -> Vec<HashMap<String, String>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/real/low-weber-rebound/reference.csv");
    let mut r = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect())
        .collect()
}

fn num(row: &HashMap<String, String>, key: &str) -> Option<f64> {
    row.get(key).and_then(|v| v.trim().parse().ok())
}

/// The region of one drop: its columns with a margin reaching half-way into the gaps beside it.
fn roi_of(row: &HashMap<String, String>, width: u32, height: u32) -> Roi {
    let (x0, x1) = (num(row, "x0_px").unwrap() as u32, num(row, "x1_px").unwrap() as u32);
    Roi { x0: x0.saturating_sub(20), y0: 0, x1: (x1 + 21).min(width), y1: height }
}

/// Analyse one drop of the reference table through its region, as a user would: the plate row of
/// the reference, and for the two drops of movie5 that barely move a white background image.
fn analyse_drop(
    dir: &Path,
    row: &HashMap<String, String>,
) -> (AnalysisSettings, splashlab::analysis::Analysis) {
    let movie = &row["movie"];
    let path = dir.join(format!("{movie}.gif"));
    let mut src = splashlab::video::open(&path).unwrap();
    let (w, h) = (src.info().width, src.info().height);
    let surface_y = num(row, "surface_y_px").unwrap();
    let drop = &row["drop"];
    // Two drops of movie5 move 12 and 24 px over the whole film while 80 px wide: no
    // background can be made from the film there. As a user would, give one: the slide's
    // white backlight, a uniform image at the film's white level.
    let moves_little = movie == "movie5" && (drop == "1" || drop == "2");
    let background = if moves_little {
        // One file per drop and thread: tests running at once must not read each other's half-written file.
        let file = std::env::temp_dir().join(format!(
            "splashlab-white-{w}x{h}-{}-{movie}-{drop}-{:?}.png",
            std::process::id(),
            std::thread::current().id()
        ));
        image::GrayImage::from_pixel(w, h, image::Luma([255])).save(&file).unwrap();
        BackgroundSource::File(file)
    } else {
        BackgroundSource::Auto
    };
    let settings = AnalysisSettings {
        view: View::Side,
        um_per_px: num(row, "scale_um_per_px").unwrap(),
        fps: num(row, "fps"),
        // The plate's first row: the surface lies half a pixel above it.
        plate_row: Some((surface_y + 0.5).round() as u32),
        roi: Some(roi_of(row, w, h)),
        background,
        ..AnalysisSettings::default()
    };
    let a = analyze(src.as_mut(), &settings).unwrap_or_else(|e| panic!("{movie} drop {drop}: {e}"));
    (settings, a)
}

#[test]
fn each_drop_of_the_published_movies_matches_the_independent_measurement() {
    let Some(dir) = real_dir() else { return };
    let mut checked = 0;
    for row in reference() {
        let (movie, drop) = (&row["movie"], &row["drop"]);
        let (settings, a) = analyse_drop(&dir, &row);
        let s = a.summary();
        let label = format!("{movie} drop {drop}");
        // Impact frame within the reference's ±1 frame.
        let impact_ref = num(&row, "impact_frame").unwrap() as i64;
        let impact = s.impact_frame.unwrap() as i64;
        println!("{label}: impact frame {impact} (reference {impact_ref}); warnings {:?}", s.warnings);
        assert!((impact - impact_ref).abs() <= 1, "{label}: impact frame {impact}, reference {impact_ref}");
        // Impact speed: within 3 standard errors of the two, and 10 %.
        let (u, u_err) = (s.impact_speed_m_s.unwrap(), s.impact_speed_err_m_s.unwrap());
        let (u_ref, u_ref_err) =
            (num(&row, "impact_speed_m_s").unwrap(), num(&row, "impact_speed_unc_m_s").unwrap());
        println!("{label}: U = {u:.4} ± {u_err:.4} m/s (reference {u_ref:.4} ± {u_ref_err:.4})");
        assert!(
            (u - u_ref).abs() <= 3.0 * u_err.hypot(u_ref_err) || (u / u_ref - 1.0).abs() < 0.03,
            "{label}: U = {u} ± {u_err} against {u_ref} ± {u_ref_err}"
        );
        assert!((u / u_ref - 1.0).abs() < 0.10, "{label}: U = {u} against {u_ref}");
        // Scale and rate as the README infers them agree with gravity: no warning.
        assert!(!s.warnings.iter().any(|w| w.contains("accelerates")), "{label}: {:?}", s.warnings);
        // The rebound: every drop lifts off.
        assert_eq!(s.detached, Some(true), "{label}");
        assert_eq!(s.bounced, Some(true), "{label}");
        assert!(!s.splashed, "{label}: {:#?}", a.tracks.iter().filter(|t| t.ejected).collect::<Vec<_>>());
        match num(&row, "max_rise_centroid_m") {
            // The reference measures the rise above the centroid's height in the impact frame.
            Some(rise_ref) => {
                let k = s.impact_frame.unwrap();
                let h_k = a.height_m(&a.frames[k]).unwrap();
                let top = a.frames[k..].iter().filter_map(|r| a.height_m(r)).fold(f64::MIN, f64::max);
                let rise = top - h_k;
                let tol = 2.0 * settings.um_per_px * 1e-6 + 0.03 * rise_ref;
                println!("{label}: rise {:.1} µm (reference {:.1} µm)", rise * 1e6, rise_ref * 1e6);
                assert!((rise - rise_ref).abs() <= tol, "{label}: rise {rise} against {rise_ref}");
                assert_eq!(s.rising_at_end, Some(false), "{label}");
            }
            // The film ends before the apex: the rise is a lower bound, and flagged as one.
            None => assert_eq!(s.rising_at_end, Some(true), "{label}: the film ends while the drop rises"),
        }
        checked += 1;
    }
    assert_eq!(checked, 6, "six drops in the reference table");
}

#[test]
fn without_a_region_the_drop_that_reaches_the_plate_is_followed_and_the_others_named() {
    let Some(dir) = real_dir() else { return };
    let mut src = splashlab::video::open(&dir.join("movie7.gif")).unwrap();
    let settings = AnalysisSettings {
        view: View::Side,
        um_per_px: 3.6023,
        fps: Some(3000.0),
        plate_row: Some(395),
        ..AnalysisSettings::default()
    };
    let s = analyze(src.as_mut(), &settings).unwrap().summary();
    println!("{s:#?}");
    assert_eq!(s.other_drops, 1, "{:?}", s.warnings);
    assert!(s.warnings.iter().any(|w| w.contains("X0,Y0,X1,Y1 (roi)")), "{:?}", s.warnings);
    assert!(!s.splashed, "labels, the scale bar and the other drop are not ejecta");
    assert!((s.impact_frame.unwrap() as i64 - 56).abs() <= 1);
}

/// β_max, the contact time and the restitution of each drop against the reference (its README
/// says how each was measured). Tolerances: β_max within 2 of the two errors combined; the
/// contact time within one frame of the reference's frame count (both count frames, ±1 frame
/// each); the restitution within 2 of the two errors combined or 5 %, whichever is wider (the
/// reference fits the axisymmetric centre of mass with a free acceleration, the analysis the
/// area centroid with g fixed). Prints the comparison as a table (docs/analysis-accuracy.md).
#[test]
fn each_drops_beta_max_contact_time_and_restitution_match_the_reference() {
    let Some(dir) = real_dir() else { return };
    println!("| drop | β_max (reference) | contact time ms (reference) | restitution (reference) | D₀ µm (reference) |");
    println!("|---|---|---|---|---|");
    let mut checked = 0;
    for row in reference() {
        let (movie, drop) = (&row["movie"], &row["drop"]);
        let label = format!("{movie} drop {drop}");
        let (settings, a) = analyse_drop(&dir, &row);
        let m = a.summary().metrics;
        let fps = settings.fps.unwrap();
        let (beta, beta_err) = (m.beta_max.unwrap(), m.beta_max_err.unwrap());
        let (beta_ref, beta_ref_err) = (num(&row, "beta_max").unwrap(), num(&row, "beta_max_unc").unwrap());
        let tc = m.contact_time_s.unwrap_or_else(|| panic!("{label}: {:?}", m.contact_time_missing));
        let tc_ref = num(&row, "contact_time_s").unwrap();
        let (e, e_err) = (
            m.restitution.unwrap_or_else(|| panic!("{label}: {:?}", m.restitution_missing)),
            m.restitution_err.unwrap(),
        );
        let (e_ref, e_ref_err) = (num(&row, "restitution").unwrap(), num(&row, "restitution_unc").unwrap());
        let (d0, d0_ref) = (m.d0_m.unwrap(), num(&row, "d0_m").unwrap());
        println!(
            "| {label} | {beta:.3} ± {beta_err:.3} ({beta_ref:.3} ± {beta_ref_err:.3}) | {:.2} ± {:.2} ({:.2} ± {:.2}) | \
             {e:.3} ± {e_err:.3} ({e_ref:.3} ± {e_ref_err:.3}; centroid {:.3}) | {:.1} ± {:.1} ({:.1}) |",
            tc * 1e3,
            m.contact_time_err_s.unwrap() * 1e3,
            tc_ref * 1e3,
            1e3 / fps,
            num(&row, "restitution_centroid").unwrap(),
            d0 * 1e6,
            m.d0_err_m.unwrap() * 1e6,
            d0_ref * 1e6
        );
        assert!(
            (beta - beta_ref).abs() <= 2.0 * beta_err.hypot(beta_ref_err),
            "{label}: β_max {beta} ± {beta_err} against {beta_ref} ± {beta_ref_err}"
        );
        assert!((tc - tc_ref).abs() * fps <= 1.001, "{label}: contact time {tc} against {tc_ref}");
        assert!(
            (e - e_ref).abs() <= (2.0 * e_err.hypot(e_ref_err)).max(0.05 * e_ref),
            "{label}: restitution {e} ± {e_err} against {e_ref} ± {e_ref_err}"
        );
        checked += 1;
    }
    assert_eq!(checked, 6, "six drops in the reference table");
}
