//! Batches: many recordings listed in a manifest, analysed in parallel into one outcomes table.
//!
//! The manifest is a CSV file with one row per recording. Columns (header names, any order):
//!
//! | column | required | meaning |
//! |---|---|---|
//! | `video` | yes | the recording, relative to the manifest's folder (or absolute) |
//! | `view` | yes | `side` or `bottom` |
//! | `scale_um_per_px` | yes | object-space scale (µm/px) |
//! | `run_id` | no | a name for the run (default: the video's file stem); unique |
//! | `fps` | no | frame rate, when the file has none or it is wrong |
//! | `particle`, `liquid` | no | names from the materials (P1, water, ...) |
//! | `radius_m`, `particle_density_kg_m3` | no | numbers, over the particle's |
//! | `viscosity_pa_s`, `surface_tension_n_m`, `liquid_density_kg_m3` | no | numbers, over the liquid's |
//! | `packing_fraction` | no | φ, for the droplet's E_p (default 0.59, the paper's) |
//! | `impact_speed_m_s` | no | U when the view cannot measure it (bottom views), e.g. from the release height |
//! | `plate_row`, `threshold` | no | as `--plate-row`, `--threshold` of `analyze` |
//! | `roi` | no | as `--roi`: `X0 Y0 X1 Y1` (or comma-separated in a quoted cell), one drop of several |
//! | `background` | no | as `--background`: an image of the empty scene, relative to the manifest's folder |
//! | `background_frames` | no | as `--background-frames`: `A..B`, 0-based, B excluded |
//!
//! The whole manifest is checked before the first run ([`check_manifest`]):
//!
//! - refused (bad input, nothing run): a wrong header; a row whose recording or background
//!   image does not exist, whose value is not valid (a view other than side or bottom, a number
//!   that is not positive, an unknown material, a bad region); two rows with the same run id
//!   (both lines named). Each would only give a failed row, found an analysis later.
//! - warned (the batch runs): what a later stage will not be able to do with the batch's
//!   output. `onset` (and `compare`, which reads the same table) needs every row's particle and
//!   liquid and their numbers (`radius_m`, `particle_density_kg_m3`, `viscosity_pa_s`,
//!   `surface_tension_n_m`: from the names or given), and an impact speed, which a bottom view
//!   cannot measure (give `impact_speed_m_s`).
//!
//! A run's id is its `run_id` cell, else the recording's file stem (`films/p2_1.cine` is
//! `p2_1`); ids must be unique.
//!
//! `outcomes.csv` starts with exactly the columns of [`crate::outcomes::OUTCOME_COLUMNS`] (the `onset` command
//! reads them) and then a few more, among them the impact metrics with their errors (D₀, β_max,
//! contact time, take-off speed, restitution, the ejected objects' diameter and speed quartiles
//! and total area: `docs/metrics.md`) and the drop's Weber number We = ρ_susp U² D₀ / σ with its
//! error and what it is made of (`liquid_density_kg_m3`, `packing_fraction`,
//! `suspension_density_kg_m3`, `drop_weber`, `drop_weber_err`). A run that fails is reported with `status = failed` and its
//! error, and the others go on. Each run's own `summary.json`, `frames.csv`, `ejecta.csv` and
//! `review.html` go to `runs/RUN_ID/`, and `index.html` links every run's page with its status
//! and key numbers. A cache file in the output folder remembers each run's inputs (the video's
//! size and modification time and the manifest row): a rerun reuses runs whose inputs did not
//! change.

use super::background::BackgroundSource;
use super::{analyze, AnalysisSettings, DropletMaterial, View};
use crate::error::{Error, Result};
use crate::materials::{Materials, Origin};
use crate::outcomes::{outcomes_csv, Outcome};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

const MANIFEST_COLUMNS: &[&str] = &[
    "run_id",
    "video",
    "view",
    "scale_um_per_px",
    "fps",
    "particle",
    "liquid",
    "radius_m",
    "particle_density_kg_m3",
    "viscosity_pa_s",
    "surface_tension_n_m",
    "liquid_density_kg_m3",
    "packing_fraction",
    "impact_speed_m_s",
    "plate_row",
    "threshold",
    "roi",
    "background",
    "background_frames",
];

/// A manifest row, its values resolved.
#[derive(Debug, Clone)]
struct Run {
    line: usize,
    run_id: String,
    video_text: String,
    video: PathBuf,
    raw: String,
    resolved: std::result::Result<Resolved, String>,
}

#[derive(Debug, Clone)]
struct Resolved {
    settings: AnalysisSettings,
    particle: Option<String>,
    liquid: Option<String>,
    radius_m: Option<f64>,
    particle_density_kg_m3: Option<f64>,
    viscosity_pa_s: Option<f64>,
    surface_tension_n_m: Option<f64>,
    liquid_density_kg_m3: Option<f64>,
    packing_fraction: f64,
    manifest_speed_m_s: Option<f64>,
}

/// What a batch did.
#[derive(Debug, Clone)]
pub struct BatchReport {
    /// Every run's outcome, in manifest order.
    pub outcomes: Vec<Outcome>,
    /// Runs taken from the cache.
    pub reused: usize,
}

impl BatchReport {
    /// Runs that failed.
    pub fn failed(&self) -> usize {
        self.outcomes.iter().filter(|o| o.status != "ok").count()
    }
}

#[derive(Debug, Default, Serialize, Deserialize)]
struct Cache {
    entries: BTreeMap<String, CacheEntry>,
}

#[derive(Debug, Serialize, Deserialize)]
struct CacheEntry {
    key: String,
    outcome: Outcome,
}

/// What [`check_manifest`] found in a manifest that can run.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestCheck {
    /// Rows (runs).
    pub runs: usize,
    /// What later stages will not be able to do with the batch's output, one sentence each.
    pub warnings: Vec<String>,
}

/// The most rows a refusal lists one by one.
const LISTED_PROBLEMS: usize = 20;

/// Check a whole manifest before any run (see the module's docs): an error (bad input) for
/// what would make runs fail, warnings for what only a later stage needs.
pub fn check_manifest(path: &Path, materials: &Materials) -> Result<ManifestCheck> {
    let runs = read_manifest(path, materials)?;
    let mut problems = vec![];
    let mut without_materials = vec![];
    let mut bottom_without_speed = vec![];
    for run in &runs {
        let r = match &run.resolved {
            Err(e) => {
                problems.push(e.clone());
                continue;
            }
            Ok(r) => r,
        };
        if !run.video.exists() {
            problems.push(format!(
                "{}: line {}, column video: no such file or folder `{}`",
                path.display(),
                run.line,
                run.video.display()
            ));
        }
        if let BackgroundSource::File(f) = &r.settings.background {
            if !f.is_file() {
                problems.push(format!(
                    "{}: line {}, column background: no such file `{}`",
                    path.display(),
                    run.line,
                    f.display()
                ));
            }
        }
        let numbers = [r.radius_m, r.particle_density_kg_m3, r.viscosity_pa_s, r.surface_tension_n_m];
        if r.particle.is_none() || r.liquid.is_none() || numbers.iter().any(Option::is_none) {
            without_materials.push(run.line);
        }
        if r.settings.view == View::Bottom && r.manifest_speed_m_s.is_none() {
            bottom_without_speed.push(run.line);
        }
    }
    if !problems.is_empty() {
        let n = problems.len();
        let mut listed: Vec<String> = problems.into_iter().take(LISTED_PROBLEMS).collect();
        if n > LISTED_PROBLEMS {
            listed.push(format!("... and {} more", n - LISTED_PROBLEMS));
        }
        return Err(Error::input(
            path,
            "rows",
            format!(
                "{n} of {} rows cannot be analysed, so nothing was run; fix them and run again:\n  {}",
                runs.len(),
                listed.join("\n  ")
            ),
        ));
    }
    let lines = |v: &[usize]| {
        let shown: Vec<String> = v.iter().take(LISTED_PROBLEMS).map(|l| l.to_string()).collect();
        let more = if v.len() > LISTED_PROBLEMS {
            format!(" and {} more", v.len() - LISTED_PROBLEMS)
        } else {
            String::new()
        };
        format!("{}{more}", shown.join(", "))
    };
    let mut warnings = vec![];
    if !without_materials.is_empty() {
        warnings.push(format!(
            "{}: {} of {} rows (lines {}) lack a particle or liquid name or one of their numbers (radius_m, \
             particle_density_kg_m3, viscosity_pa_s, surface_tension_n_m): the batch analyses them, but onset and \
             compare will refuse outcomes.csv until those cells are filled",
            path.display(),
            without_materials.len(),
            runs.len(),
            lines(&without_materials)
        ));
    }
    if !bottom_without_speed.is_empty() {
        warnings.push(format!(
            "{}: {} bottom-view rows (lines {}) have no impact_speed_m_s, which a bottom view cannot measure: \
             their outcomes will have no impact speed, We_p or St, and onset will refuse outcomes.csv",
            path.display(),
            bottom_without_speed.len(),
            lines(&bottom_without_speed)
        ));
    }
    Ok(ManifestCheck { runs: runs.len(), warnings })
}

/// Name of the cache file in the output folder.
pub const CACHE_FILE: &str = ".splashlab-batch-cache.json";

/// Run a batch: check `manifest` whole ([`check_manifest`]: bad input is refused before any
/// run), analyse every run (in parallel) into `out`, write `out/outcomes.csv` and
/// `out/index.html`. `on_done` is called after each run (for a progress bar). A run that fails
/// all the same (a recording that cannot be analysed) is a `failed` row and the others go on.
pub fn run_batch(
    manifest: &Path,
    out: &Path,
    materials: &Materials,
    on_done: &(dyn Fn(&Outcome) + Sync),
) -> Result<BatchReport> {
    check_manifest(manifest, materials)?;
    let runs = read_manifest(manifest, materials)?;
    std::fs::create_dir_all(out.join("runs")).map_err(|e| Error::write(out, e))?;
    let cache_path = out.join(CACHE_FILE);
    let cache: Cache =
        std::fs::read(&cache_path).ok().and_then(|b| serde_json::from_slice(&b).ok()).unwrap_or_default();
    let results: Vec<(Outcome, Option<String>, bool)> = runs
        .par_iter()
        .map(|run| {
            let key = input_key(run);
            if let (Some(k), Some(e)) = (&key, cache.entries.get(&run.run_id)) {
                if &e.key == k
                    && e.outcome.status == "ok"
                    && out.join("runs").join(&run.run_id).join("summary.json").exists()
                    && out.join("runs").join(&run.run_id).join("review.html").exists()
                {
                    // An entry cached before the drop's Weber number was written gets it here.
                    let mut o = e.outcome.clone();
                    if let (None, Ok(r)) = (o.packing_fraction, &run.resolved) {
                        add_drop_weber(&mut o, r);
                    }
                    on_done(&o);
                    return (o, key, true);
                }
            }
            let o = run_one(run, out);
            on_done(&o);
            (o, key, false)
        })
        .collect();
    let reused = results.iter().filter(|r| r.2).count();
    let mut new_cache = Cache::default();
    for (o, key, _) in &results {
        if let (Some(k), "ok") = (key, o.status.as_str()) {
            new_cache.entries.insert(o.run_id.clone(), CacheEntry { key: k.clone(), outcome: o.clone() });
        }
    }
    let outcomes: Vec<Outcome> = results.into_iter().map(|r| r.0).collect();
    crate::fsutil::write_atomic(&out.join("outcomes.csv"), &outcomes_csv(&outcomes)?)?;
    let has_page = |id: &str| out.join("runs").join(id).join("review.html").is_file();
    crate::fsutil::write_atomic(
        &out.join("index.html"),
        super::review::batch_index(&outcomes, &has_page).as_bytes(),
    )?;
    crate::fsutil::write_json_atomic(&cache_path, &new_cache)?;
    Ok(BatchReport { outcomes, reused })
}

/// The video's size and modification time and the manifest row, or `None` when the video
/// cannot be looked at (the run will fail and is not cached).
fn input_key(run: &Run) -> Option<String> {
    let meta = std::fs::metadata(&run.video).ok()?;
    let stamp = |m: &std::fs::Metadata| {
        m.modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map(|d| d.as_nanos())
            .unwrap_or(0)
    };
    let (size, mtime) = if meta.is_dir() {
        // A folder of images: every file's size and the newest time.
        let mut size = 0u64;
        let mut mtime = stamp(&meta);
        for e in std::fs::read_dir(&run.video).ok()?.flatten() {
            if let Ok(m) = e.metadata() {
                size += m.len();
                mtime = mtime.max(stamp(&m));
            }
        }
        (size, mtime)
    } else {
        (meta.len(), stamp(&meta))
    };
    Some(format!("{size}:{mtime}:{}", run.raw))
}

fn run_one(run: &Run, out: &Path) -> Outcome {
    let mut o = Outcome {
        run_id: run.run_id.clone(),
        video: run.video_text.clone(),
        particle: None,
        liquid: None,
        radius_m: None,
        particle_density_kg_m3: None,
        viscosity_pa_s: None,
        surface_tension_n_m: None,
        impact_speed_m_s: None,
        impact_speed_err_m_s: None,
        particle_weber: None,
        stokes: None,
        splashed: None,
        ejected_count: None,
        bounced: None,
        ep_over_ek: None,
        max_rise_m: None,
        status: "failed".into(),
        error: None,
        view: None,
        impact_speed_source: None,
        detached: None,
        impact_frame: None,
        frames: None,
        manifest_line: run.line,
        ..Outcome::default()
    };
    let r = match &run.resolved {
        Ok(r) => r,
        Err(e) => {
            o.error = Some(e.clone());
            return o;
        }
    };
    o.particle = r.particle.clone();
    o.liquid = r.liquid.clone();
    o.radius_m = r.radius_m;
    o.particle_density_kg_m3 = r.particle_density_kg_m3;
    o.viscosity_pa_s = r.viscosity_pa_s;
    o.surface_tension_n_m = r.surface_tension_n_m;
    o.view = Some(r.settings.view);
    let result = (|| -> Result<super::Summary> {
        let mut source = crate::video::open(&run.video)?;
        let a = analyze(source.as_mut(), &r.settings)?;
        let staged = crate::fsutil::StagedDir::replacing(
            &out.join("runs").join(&run.run_id),
            "summary.json",
            &[&run.video],
        )?;
        super::output::write_all(&a, source.as_mut(), staged.path(), 0)?;
        staged.commit()?;
        Ok(a.summary())
    })();
    match result {
        Err(e) => o.error = Some(e.to_string()),
        Ok(s) => {
            o.status = "ok".into();
            let (u, err, src) = match (s.impact_speed_m_s, r.manifest_speed_m_s) {
                (Some(u), _) => (Some(u), s.impact_speed_err_m_s, Some("measured")),
                (None, Some(u)) => (Some(u), None, Some("manifest")),
                (None, None) => (None, None, None),
            };
            o.impact_speed_m_s = u;
            o.impact_speed_err_m_s = err;
            o.impact_speed_source = src.map(String::from);
            if let (Some(u), Some(rp), Some(rho)) = (u, r.radius_m, r.particle_density_kg_m3) {
                o.particle_weber =
                    r.surface_tension_n_m.map(|s| crate::physics::particle_weber(rho, rp, u, s));
                o.stokes = r.viscosity_pa_s.map(|m| crate::physics::stokes(rho, rp, u, m));
            }
            o.splashed = Some(s.splashed);
            o.ejected_count = Some(s.ejected_count);
            o.bounced = s.bounced;
            o.detached = s.detached;
            o.ep_over_ek = s.ep_over_ek;
            o.max_rise_m = s.max_rise_m;
            o.impact_frame = s.impact_frame;
            o.frames = Some(s.frames);
            let m = &s.metrics;
            o.d0_m = m.d0_m;
            o.d0_err_m = m.d0_err_m;
            o.beta_max = m.beta_max;
            o.beta_max_err = m.beta_max_err;
            o.beta_max_time_s = m.beta_max_time_s;
            o.contact_time_s = m.contact_time_s;
            o.contact_time_err_s = m.contact_time_err_s;
            o.takeoff_speed_m_s = m.takeoff_speed_m_s;
            o.takeoff_speed_err_m_s = m.takeoff_speed_err_m_s;
            o.restitution = m.restitution;
            o.restitution_err = m.restitution_err;
            o.ejected_diameter_median_um = m.ejected_diameter_um.map(|q| q.median);
            o.ejected_diameter_q1_um = m.ejected_diameter_um.map(|q| q.q1);
            o.ejected_diameter_q3_um = m.ejected_diameter_um.map(|q| q.q3);
            o.ejected_speed_median_m_s = m.ejected_speed_m_s.map(|q| q.median);
            o.ejected_speed_q1_m_s = m.ejected_speed_m_s.map(|q| q.q1);
            o.ejected_speed_q3_m_s = m.ejected_speed_m_s.map(|q| q.q3);
            o.ejected_total_area_m2 = m.ejected_total_area_m2;
        }
    }
    add_drop_weber(&mut o, r);
    o
}

/// ρ_l, φ, ρ_susp and the drop's Weber number with its error, from the row and the run's U and D₀.
fn add_drop_weber(o: &mut Outcome, r: &Resolved) {
    o.liquid_density_kg_m3 = r.liquid_density_kg_m3;
    o.packing_fraction = Some(r.packing_fraction);
    o.suspension_density_kg_m3 = None;
    o.suspension_density_kg_m3 = o.suspension_density();
    (o.drop_weber, o.drop_weber_err) = (None, None);
    let we = o.drop_weber_with_err();
    o.drop_weber = we.map(|w| w.0);
    o.drop_weber_err = we.and_then(|w| w.1);
}

/// Read and check a manifest: the header must be right (else an error); each row is resolved,
/// and a bad value fails only its run.
fn read_manifest(path: &Path, materials: &Materials) -> Result<Vec<Run>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut rdr =
        csv::ReaderBuilder::new().trim(csv::Trim::All).comment(Some(b'#')).from_reader(text.as_bytes());
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| Error::input(path, "line 1", format!("cannot read the header: {e}")))?
        .iter()
        .map(String::from)
        .collect();
    for (i, h) in header.iter().enumerate() {
        if !MANIFEST_COLUMNS.contains(&h.as_str()) {
            return Err(Error::input(
                path,
                format!("line 1, column {}", i + 1),
                format!("unknown column `{h}`; known: {}", MANIFEST_COLUMNS.join(", ")),
            ));
        }
    }
    for need in ["video", "view", "scale_um_per_px"] {
        if !header.iter().any(|h| h == need) {
            return Err(Error::input(path, "line 1", format!("missing the required column `{need}`")));
        }
    }
    let mut runs = Vec::new();
    let mut ids: HashMap<String, usize> = HashMap::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            Error::input(path, format!("line {line}"), e.to_string())
        })?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        let get = |name: &str| -> Option<&str> {
            header.iter().position(|h| h == name).and_then(|i| rec.get(i)).filter(|v| !v.is_empty())
        };
        let video_text = get("video").unwrap_or("").to_string();
        let video = base.join(&video_text);
        let run_id = match get("run_id") {
            Some(id) => id.to_string(),
            None => Path::new(&video_text)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        if run_id.is_empty() || run_id.contains(['/', '\\']) || run_id.starts_with('.') {
            return Err(Error::input(
                path,
                format!("line {line}"),
                format!("bad run id `{run_id}`: give a `run_id` (a plain name)"),
            ));
        }
        if let Some(first) = ids.insert(run_id.clone(), line) {
            let from = if get("run_id").is_some() { "its run_id" } else { "the file stem of its video" };
            return Err(Error::input(
                path,
                format!("lines {first} and {line}"),
                format!(
                    "both rows get the run id `{run_id}` (line {line} from {from}; without a run_id cell a \
                     run's id is its video's file stem): give each row its own `run_id`"
                ),
            ));
        }
        let raw = rec.iter().collect::<Vec<_>>().join(",");
        let resolved = resolve(path, line, &get, materials);
        runs.push(Run { line, run_id, video_text, video, raw, resolved });
    }
    Ok(runs)
}

fn resolve<'a>(
    path: &Path,
    line: usize,
    get: &dyn Fn(&str) -> Option<&'a str>,
    materials: &Materials,
) -> std::result::Result<Resolved, String> {
    let at = |col: &str, msg: String| format!("{}: line {line}, column {col}: {msg}", path.display());
    let num = |col: &str| -> std::result::Result<Option<f64>, String> {
        match get(col) {
            None => Ok(None),
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(Some(x)),
                _ => Err(at(col, format!("expected a positive number, got `{v}`"))),
            },
        }
    };
    if get("video").is_none() {
        return Err(at("video", "empty: expected the recording's path".into()));
    }
    let view = match get("view") {
        Some("side") => View::Side,
        Some("bottom") => View::Bottom,
        other => {
            return Err(at("view", format!("expected `side` or `bottom`, got `{}`", other.unwrap_or(""))))
        }
    };
    let scale = num("scale_um_per_px")?
        .ok_or_else(|| at("scale_um_per_px", "empty: expected µm per pixel".into()))?;
    let origin =
        |col: &str| Origin::Field { file: path.to_path_buf(), field: format!("line {line}, column {col}") };
    let particle =
        materials.particle_if_named(get("particle"), &origin("particle")).map_err(|e| e.to_string())?;
    let liquid = materials.liquid_if_named(get("liquid"), &origin("liquid")).map_err(|e| e.to_string())?;
    let radius_m = num("radius_m")?.or(particle.as_ref().map(|p| p.radius_m));
    let rho_p = num("particle_density_kg_m3")?.or(particle.as_ref().map(|p| p.density_kg_m3));
    let mu = match get("viscosity_pa_s") {
        Some(_) => num("viscosity_pa_s")?,
        None => liquid.as_ref().map(|l| l.viscosity_pa_s),
    };
    let sigma = num("surface_tension_n_m")?.or(liquid.as_ref().map(|l| l.surface_tension_n_m));
    let rho_l = num("liquid_density_kg_m3")?.or(liquid.as_ref().map(|l| l.density_kg_m3));
    let phi = num("packing_fraction")?.unwrap_or(0.59);
    if phi >= 1.0 {
        return Err(at("packing_fraction", format!("expected a fraction below 1, got {phi}")));
    }
    let plate_row = match get("plate_row") {
        None => None,
        Some(v) => {
            Some(v.parse::<u32>().map_err(|_| at("plate_row", format!("expected a row number, got `{v}`")))?)
        }
    };
    let threshold = num("threshold")?;
    let roi = match get("roi") {
        None => None,
        Some(v) => Some(
            v.replace(char::is_whitespace, ",")
                .split(',')
                .filter(|p| !p.is_empty())
                .collect::<Vec<_>>()
                .join(",")
                .parse::<super::Roi>()
                .map_err(|e| at("roi", e))?,
        ),
    };
    let background = match (get("background"), get("background_frames")) {
        (Some(_), Some(_)) => {
            return Err(at("background_frames", "give `background` or `background_frames`, not both".into()))
        }
        (Some(file), None) => {
            BackgroundSource::File(path.parent().map(Path::to_path_buf).unwrap_or_default().join(file))
        }
        (None, Some(v)) => {
            let bad = || {
                at(
                    "background_frames",
                    format!("expected A..B (0-based frames, B excluded, A < B), got `{v}`"),
                )
            };
            let (a, b) = v.split_once("..").ok_or_else(bad)?;
            let (a, b) = (
                a.trim().parse::<usize>().map_err(|_| bad())?,
                b.trim().parse::<usize>().map_err(|_| bad())?,
            );
            if a >= b {
                return Err(bad());
            }
            BackgroundSource::Frames { start: a, end: b }
        }
        (None, None) => BackgroundSource::Auto,
    };
    let settings = AnalysisSettings {
        roi,
        background,
        view,
        um_per_px: scale,
        fps: num("fps")?,
        plate_row,
        threshold,
        droplet: match (rho_p, rho_l) {
            (Some(p), Some(l)) => Some(DropletMaterial {
                packing_fraction: phi,
                particle_density_kg_m3: p,
                liquid_density_kg_m3: l,
                radius_m: None,
            }),
            _ => None,
        },
        ..AnalysisSettings::default()
    };
    Ok(Resolved {
        settings,
        particle: get("particle").map(String::from),
        liquid: get("liquid").map(String::from),
        radius_m,
        particle_density_kg_m3: rho_p,
        viscosity_pa_s: mu,
        surface_tension_n_m: sigma,
        liquid_density_kg_m3: rho_l,
        packing_fraction: phi,
        manifest_speed_m_s: num("impact_speed_m_s")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_header_errors_are_bad_input_and_row_errors_fail_only_their_run() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.csv");
        let mats = Materials::builtin();
        std::fs::write(&m, "video,view,scale,particle\n").unwrap();
        let e = read_manifest(&m, &mats).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("unknown column `scale`"), "{e}");
        std::fs::write(&m, "video,view\n").unwrap();
        assert!(read_manifest(&m, &mats).unwrap_err().to_string().contains("scale_um_per_px"));
        std::fs::write(
            &m,
            "run_id,video,view,scale_um_per_px,particle,liquid\na,a.tif,side,20,P2,water\nb,b.tif,side,20,P2,honey\nc,c.tif,top,20,,\n",
        )
        .unwrap();
        let runs = read_manifest(&m, &mats).unwrap();
        assert_eq!(runs.len(), 3);
        let a = runs[0].resolved.as_ref().unwrap();
        assert_eq!(a.viscosity_pa_s, Some(1.0e-3));
        assert_eq!(a.radius_m, Some(138e-6));
        let b = runs[1].resolved.as_ref().unwrap_err();
        assert!(b.contains("line 3") && b.contains("unknown liquid `honey`"), "{b}");
        let c = runs[2].resolved.as_ref().unwrap_err();
        assert!(c.contains("column view"), "{c}");
        std::fs::write(&m, "video,view,scale_um_per_px\nx/a.tif,side,20\ny/a.tif,side,20\n").unwrap();
        let e = read_manifest(&m, &mats).unwrap_err();
        assert!(
            e.is_bad_input() && e.to_string().contains("lines 2 and 3: both rows get the run id `a`"),
            "{e}"
        );
        assert!(e.to_string().contains("file stem"), "{e}");
    }

    #[test]
    fn the_whole_manifest_is_checked_before_any_run_and_later_stages_warned_of() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.csv");
        let mats = Materials::builtin();
        std::fs::write(dir.path().join("a.tif"), b"").unwrap();
        // Row 3: no such file; row 4: a bad number; both named, nothing run.
        std::fs::write(
            &m,
            "run_id,video,view,scale_um_per_px,particle,liquid\na,a.tif,side,20,P2,water\nb,b.tif,side,20,P2,water\n\
             c,a.tif,side,-3,P2,water\n",
        )
        .unwrap();
        let e = check_manifest(&m, &mats).unwrap_err();
        let text = e.to_string();
        assert!(e.is_bad_input() && text.contains("2 of 3 rows cannot be analysed"), "{text}");
        assert!(text.contains("line 3, column video: no such file") && text.contains("b.tif"), "{text}");
        assert!(text.contains("line 4, column scale_um_per_px"), "{text}");
        let out = dir.path().join("out");
        assert!(run_batch(&m, &out, &mats, &|_| {}).is_err());
        assert!(!out.exists(), "a refused batch writes nothing");
        // Runnable, but onset will lack the materials of line 3 and the speed of line 4.
        std::fs::write(
            &m,
            "run_id,video,view,scale_um_per_px,particle,liquid\na,a.tif,side,20,P2,water\nb,a.tif,side,20,,\n\
             c,a.tif,bottom,20,P2,water\n",
        )
        .unwrap();
        let c = check_manifest(&m, &mats).unwrap();
        assert_eq!((c.runs, c.warnings.len()), (3, 2), "{:?}", c.warnings);
        assert!(
            c.warnings[0].contains("1 of 3 rows (lines 3)") && c.warnings[0].contains("onset"),
            "{:?}",
            c.warnings
        );
        assert!(
            c.warnings[1].contains("bottom-view rows (lines 4)")
                && c.warnings[1].contains("impact_speed_m_s")
        );
        std::fs::write(&m, "run_id,video,view,scale_um_per_px,particle,liquid\na,a.tif,side,20,P2,water\n")
            .unwrap();
        assert!(check_manifest(&m, &mats).unwrap().warnings.is_empty());
    }

    #[test]
    fn region_and_background_columns_reach_the_settings_and_bad_ones_fail_their_run() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.csv");
        let mats = Materials::builtin();
        std::fs::write(
            &m,
            "run_id,video,view,scale_um_per_px,roi,background,background_frames\n\
             a,a.gif,side,5,10 0 120 336,white.png,\n\
             b,a.gif,side,5,\"130,0,250,336\",,0..4\n\
             c,a.gif,side,5,9 9 3 3,,\n\
             d,a.gif,side,5,,white.png,0..4\n\
             e,a.gif,side,5,,,4..2\n",
        )
        .unwrap();
        let runs = read_manifest(&m, &mats).unwrap();
        let a = &runs[0].resolved.as_ref().unwrap().settings;
        assert_eq!(a.roi, Some(super::super::Roi { x0: 10, y0: 0, x1: 120, y1: 336 }));
        assert_eq!(a.background, BackgroundSource::File(dir.path().join("white.png")));
        let b = &runs[1].resolved.as_ref().unwrap().settings;
        assert_eq!(b.roi.map(|r| r.x0), Some(130));
        assert_eq!(b.background, BackgroundSource::Frames { start: 0, end: 4 });
        for (k, col) in [(2, "column roi"), (3, "not both"), (4, "column background_frames")] {
            let e = runs[k].resolved.as_ref().unwrap_err();
            assert!(e.contains(col), "row {k}: {e}");
        }
    }
}
