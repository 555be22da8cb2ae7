//! The files that camera software writes beside the images it exports, read for the frame rate
//! (and the exposure, first frame number and camera where they carry them), so that `--fps` is
//! only needed when nothing records the rate.
//!
//! | file | software | what is read |
//! |---|---|---|
//! | `*.cih` | Photron FASTCAM Viewer (PFV), text `Key : value` lines | `Record Rate(fps)`, `Shutter Speed(s)` (`1/5000` or seconds), `Start Frame`, `Camera Type` |
//! | `*.cihx` | Photron PFV 4, XML | `<recordRate>`, `<deviceName>` |
//! | `*_config.xsv` | IDT Motion Studio, INI sections | `Rate` (frames/s) and `ExposureNs` in `[Acquisition]` (other sections, such as analogue channels, have rates of their own) |
//! | `*.mii` | IDT Motion Studio, text `Key : value` lines | `Film speed 1` or `Rate` (frames/s), `Shutter time 1` (s) |
//!
//! Parsing is tolerant: keys match without regard to case or spacing, values may carry a unit
//! after the number, lines that are not `key : value` are skipped, and a value that is not a
//! number is set aside with a note rather than failing the recording.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The most read of one camera file.
const MAX_BYTES: u64 = 1 << 20;

/// The kinds of camera file, in the order they are preferred when several lie beside a
/// recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum CameraFileKind {
    /// Photron `.cih`.
    PhotronCih,
    /// Photron `.cihx` (XML).
    PhotronCihx,
    /// IDT Motion Studio `_config.xsv`.
    IdtXsv,
    /// IDT Motion Studio `.mii`.
    IdtMii,
}

impl CameraFileKind {
    /// The kind a file name says, if any.
    pub fn of(name: &str) -> Option<Self> {
        let lower = name.to_ascii_lowercase();
        if lower.ends_with(".cih") {
            Some(CameraFileKind::PhotronCih)
        } else if lower.ends_with(".cihx") {
            Some(CameraFileKind::PhotronCihx)
        } else if lower.ends_with("config.xsv") {
            Some(CameraFileKind::IdtXsv)
        } else if lower.ends_with(".mii") {
            Some(CameraFileKind::IdtMii)
        } else {
            None
        }
    }

    fn label(self) -> &'static str {
        match self {
            CameraFileKind::PhotronCih => "Photron .cih file",
            CameraFileKind::PhotronCihx => "Photron .cihx file",
            CameraFileKind::IdtXsv => "IDT Motion Studio _config.xsv file",
            CameraFileKind::IdtMii => "IDT Motion Studio .mii file",
        }
    }
}

/// What one camera file says.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFile {
    pub path: PathBuf,
    pub kind: CameraFileKind,
    /// Frames per second.
    pub fps: Option<f64>,
    /// Exposure time (s).
    pub exposure_s: Option<f64>,
    /// Number of the first saved frame (negative before the trigger).
    pub first_frame_number: Option<i64>,
    /// Camera model.
    pub camera: Option<String>,
    /// Values present in the file but not usable, each naming its line.
    pub notes: Vec<String>,
}

impl CameraFile {
    /// Read and parse `path` as a camera file of `kind`.
    pub fn read(path: &Path, kind: CameraFileKind) -> Result<Self> {
        use std::io::Read;
        let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
        let mut bytes = Vec::new();
        // Camera files are a few kilobytes: a large file of that name is read only in part.
        file.take(MAX_BYTES).read_to_end(&mut bytes).map_err(|e| Error::read(path, e))?;
        // Photron writes Shift-JIS comments on Japanese systems: the keys and numbers are ASCII.
        let text = String::from_utf8_lossy(&bytes);
        let mut f = CameraFile {
            path: path.to_path_buf(),
            kind,
            fps: None,
            exposure_s: None,
            first_frame_number: None,
            camera: None,
            notes: Vec::new(),
        };
        match kind {
            CameraFileKind::PhotronCih => f.parse_cih(&text),
            CameraFileKind::PhotronCihx => f.parse_cihx(&text),
            CameraFileKind::IdtXsv => f.parse_xsv(&text),
            CameraFileKind::IdtMii => f.parse_mii(&text),
        }
        Ok(f)
    }

    /// How the file is named in `info`'s sources: `Photron .cih file NAME`.
    pub fn describe(&self) -> String {
        let name = self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        format!("{} {name}", self.kind.label())
    }

    fn note(&mut self, line: usize, raw: &str, expected: &str) {
        let name = self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        self.notes.push(format!("{name} line {line}: \"{}\" is not {expected}", raw.trim()));
    }

    fn take_rate(&mut self, line: usize, raw: &str, value: &str) {
        if self.fps.is_some() {
            return;
        }
        match number(value).filter(|r| r.is_finite() && *r > 0.0 && *r < 1e9) {
            Some(r) => self.fps = Some(r),
            None => self.note(line, raw, "a positive frame rate"),
        }
    }

    fn take_exposure(&mut self, line: usize, raw: &str, value: &str, unit_s: f64) {
        if self.exposure_s.is_some() {
            return;
        }
        match number(value).filter(|e| e.is_finite() && *e > 0.0) {
            Some(e) => self.exposure_s = Some(e * unit_s),
            None => self.note(line, raw, "a positive exposure time"),
        }
    }

    fn parse_cih(&mut self, text: &str) {
        for (i, raw) in text.lines().enumerate() {
            let Some((key, value)) = key_value(raw, ':') else { continue };
            match key.as_str() {
                "recordrate(fps)" | "recordrate" => self.take_rate(i + 1, raw, value),
                "shutterspeed(s)" | "shutterspeed" => self.take_exposure(i + 1, raw, value, 1.0),
                "startframe" if self.first_frame_number.is_none() => {
                    match value.split_whitespace().next().and_then(|v| v.parse::<i64>().ok()) {
                        Some(n) => self.first_frame_number = Some(n),
                        None => self.note(i + 1, raw, "a frame number"),
                    }
                }
                "cameratype" if self.camera.is_none() && !value.is_empty() => {
                    self.camera = Some(format!("Photron {value}").replace("Photron Photron", "Photron"));
                }
                _ => {}
            }
        }
    }

    fn parse_cihx(&mut self, text: &str) {
        if let Some((line, value)) = xml_element(text, "recordRate") {
            let raw = format!("<recordRate>{value}</recordRate>");
            self.take_rate(line, &raw, value);
        }
        if let Some((_, value)) = xml_element(text, "deviceName") {
            if !value.trim().is_empty() {
                self.camera = Some(format!("Photron {}", value.trim()).replace("Photron Photron", "Photron"));
            }
        }
    }

    fn parse_xsv(&mut self, text: &str) {
        // Rates outside [Acquisition] belong to other devices; they are used only when the file
        // has no [Acquisition] section at all.
        let has_acquisition = text.lines().any(|l| section_name(l).is_some_and(|s| s == "acquisition"));
        let mut section = String::new();
        for (i, raw) in text.lines().enumerate() {
            if let Some(s) = section_name(raw) {
                section = s;
                continue;
            }
            if has_acquisition && section != "acquisition" {
                continue;
            }
            let Some((key, value)) = key_value(raw, '=') else { continue };
            match key.as_str() {
                "rate" | "framerate" => self.take_rate(i + 1, raw, value),
                "exposurens" => self.take_exposure(i + 1, raw, value, 1e-9),
                _ => {}
            }
        }
    }

    fn parse_mii(&mut self, text: &str) {
        for (i, raw) in text.lines().enumerate() {
            let Some((key, value)) = key_value(raw, ':').or_else(|| key_value(raw, '=')) else { continue };
            // Keys carry the camera's index ("Film speed 1"): the first camera's value is read.
            let key = key.trim_end_matches(|c: char| c.is_ascii_digit());
            match key {
                "filmspeed" | "rate" | "framerate" | "recordrate" => self.take_rate(i + 1, raw, value),
                "shuttertime" => self.take_exposure(i + 1, raw, value, 1.0),
                _ => {}
            }
        }
    }
}

/// `key SEP value` with the key lower-cased and stripped of spaces; `None` for comments, blank
/// lines and lines without the separator.
fn key_value(line: &str, sep: char) -> Option<(String, &str)> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') || line.starts_with(';') {
        return None;
    }
    let (k, v) = line.split_once(sep)?;
    let key: String = k.chars().filter(|c| !c.is_whitespace()).flat_map(char::to_lowercase).collect();
    if key.is_empty() {
        return None;
    }
    Some((key, v.trim()))
}

/// The lower-cased name of an INI section header `[Name]`.
fn section_name(line: &str) -> Option<String> {
    let t = line.trim();
    let inner = t.strip_prefix('[')?.strip_suffix(']')?;
    Some(inner.trim().to_ascii_lowercase())
}

/// The text of the first `<tag>text</tag>` and its line number.
fn xml_element<'a>(text: &'a str, tag: &str) -> Option<(usize, &'a str)> {
    let open = format!("<{tag}>");
    let start = text.find(&open)? + open.len();
    let end = start + text[start..].find(&format!("</{tag}>"))?;
    Some((text[..start].lines().count().max(1), text[start..end].trim()))
}

/// The number at the start of a value: `5000`, `5000 fps`, `1/5000`, `0,5` (a decimal comma).
fn number(value: &str) -> Option<f64> {
    let token = value.split_whitespace().next()?;
    let token = token.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    if let Some((a, b)) = token.split_once('/') {
        let (a, b) = (num(a)?, num(b)?);
        return (b != 0.0).then(|| a / b);
    }
    num(token)
}

fn num(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().or_else(|| s.replace(',', ".").parse().ok())
}

/// The camera files that describe a recording, the preferred first, with what they agree on.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CameraFiles {
    pub files: Vec<CameraFile>,
    /// Camera files found but not readable, with the reason.
    pub unread: Vec<String>,
}

/// A value taken from the camera files and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Sourced<T> {
    pub value: T,
    /// `Photron .cih file X`, followed by any other file that says otherwise.
    pub source: String,
}

impl CameraFiles {
    /// The camera files for a folder of images: those inside it, then those beside it named
    /// like it (`run1/` and `run1.cih`). A file whose stem is the folder's name or begins the
    /// first image's name is preferred over another of the same kind.
    pub fn for_folder(dir: &Path, first_image: Option<&str>) -> Result<Self> {
        let folder_name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let mut found: Vec<(CameraFileKind, bool, String, PathBuf)> = Vec::new();
        let entries = std::fs::read_dir(dir).map_err(|e| Error::read(dir, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| Error::read(dir, e))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                continue;
            }
            let Some(kind) = CameraFileKind::of(&name) else { continue };
            if !entry.path().is_file() {
                continue;
            }
            let stem = stem_of(&name, kind);
            let matches = !stem.is_empty()
                && (stem.eq_ignore_ascii_case(&folder_name)
                    || first_image.is_some_and(|f| f.starts_with(stem)));
            found.push((kind, !matches, name, entry.path()));
        }
        found.sort();
        let mut paths: Vec<(CameraFileKind, PathBuf)> =
            found.into_iter().map(|(k, _, _, p)| (k, p)).collect();
        paths.extend(Self::beside_paths(dir));
        Self::read_all(paths)
    }

    /// The camera files beside a video file, named like it (`movie.gif` and `movie.cih`).
    pub fn beside(path: &Path) -> Result<Self> {
        Self::read_all(Self::beside_paths(path))
    }

    fn beside_paths(path: &Path) -> Vec<(CameraFileKind, PathBuf)> {
        let (Some(parent), Some(stem)) = (path.parent(), path.file_stem()) else { return Vec::new() };
        let stem = stem.to_string_lossy();
        let stem =
            if path.is_dir() { path.file_name().map(|n| n.to_string_lossy()).unwrap_or(stem) } else { stem };
        [
            (CameraFileKind::PhotronCih, format!("{stem}.cih")),
            (CameraFileKind::PhotronCihx, format!("{stem}.cihx")),
            (CameraFileKind::IdtXsv, format!("{stem}_config.xsv")),
            (CameraFileKind::IdtMii, format!("{stem}.mii")),
        ]
        .into_iter()
        .map(|(k, n)| (k, parent.join(n)))
        .filter(|(_, p)| p.is_file())
        .collect()
    }

    /// Read each file; one that cannot be read is left out, with a note, rather than failing
    /// the recording (the rate may still come from `--fps`).
    fn read_all(paths: Vec<(CameraFileKind, PathBuf)>) -> Result<Self> {
        let mut files = Vec::new();
        let mut unread = Vec::new();
        for (kind, path) in paths {
            match CameraFile::read(&path, kind) {
                Ok(f) => files.push(f),
                Err(e) => unread.push(e.to_string()),
            }
        }
        Ok(CameraFiles { files, unread })
    }

    /// Whether no camera file was found.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty() && self.unread.is_empty()
    }

    fn pick<T: Clone + PartialEq + std::fmt::Display>(
        &self,
        get: impl Fn(&CameraFile) -> Option<T>,
    ) -> Option<Sourced<T>> {
        let first = self.files.iter().find(|f| get(f).is_some())?;
        let value = get(first)?;
        let mut source = first.describe();
        for other in &self.files {
            if let Some(v) = get(other).filter(|v| *v != value) {
                source += &format!("; {} says {v}", other.describe());
            }
        }
        Some(Sourced { value, source })
    }

    /// The frame rate (frames/s).
    pub fn fps(&self) -> Option<Sourced<f64>> {
        self.pick(|f| f.fps)
    }

    /// The exposure time (s).
    pub fn exposure_s(&self) -> Option<Sourced<f64>> {
        self.pick(|f| f.exposure_s)
    }

    /// The number of the first frame.
    pub fn first_frame_number(&self) -> Option<Sourced<i64>> {
        self.pick(|f| f.first_frame_number)
    }

    /// The camera model.
    pub fn camera(&self) -> Option<Sourced<String>> {
        self.pick(|f| f.camera.clone())
    }

    /// Values present in the files but not usable.
    pub fn notes(&self) -> Vec<String> {
        self.files.iter().flat_map(|f| f.notes.iter().cloned()).chain(self.unread.iter().cloned()).collect()
    }

    /// Fill what `info` lacks from the camera files and record where each value came from.
    pub fn fill(&self, info: &mut super::VideoInfo) {
        if info.fps.is_none() {
            if let Some(s) = self.fps() {
                info.fps = Some(s.value);
                info.set_source("fps", s.source);
            }
        }
        if info.exposure_s.is_none() {
            if let Some(s) = self.exposure_s() {
                info.exposure_s = Some(s.value);
                info.set_source("exposure_s", s.source);
            }
        }
        if info.camera.is_none() {
            if let Some(s) = self.camera() {
                info.camera = Some(s.value);
                info.set_source("camera", s.source);
            }
        }
        if !info.sources.contains_key("first_frame_number") {
            if let Some(s) = self.first_frame_number() {
                info.first_frame_number = s.value;
                info.set_source("first_frame_number", s.source);
            }
        }
        let notes = self.notes();
        if info.fps.is_none() && !notes.is_empty() {
            info.set_source("fps", format!("not recorded; {}", notes.join("; ")));
        }
    }
}

/// A camera file's name without what marks its kind: `run1` for `run1.cih` and
/// `run1_config.xsv`, empty for `_config.xsv`.
fn stem_of(name: &str, kind: CameraFileKind) -> &str {
    let cut = match kind {
        CameraFileKind::PhotronCih | CameraFileKind::IdtMii => 4,
        CameraFileKind::PhotronCihx => 5,
        CameraFileKind::IdtXsv => "config.xsv".len(),
    };
    let stem = &name[..name.len().saturating_sub(cut)];
    stem.trim_end_matches(['_', '.'])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_read_with_units_fractions_and_commas() {
        assert_eq!(number("5000"), Some(5000.0));
        assert_eq!(number("5000 fps"), Some(5000.0));
        assert_eq!(number("5000fps"), Some(5000.0));
        assert_eq!(number("1/10000"), Some(1e-4));
        assert_eq!(number("0,5"), Some(0.5));
        assert_eq!(number("abc"), None);
        assert_eq!(number("1/0"), None);
        assert_eq!(number(""), None);
    }

    #[test]
    fn kinds_come_from_the_name() {
        assert_eq!(CameraFileKind::of("C001H001S0001.cih"), Some(CameraFileKind::PhotronCih));
        assert_eq!(CameraFileKind::of("run.CIHX"), Some(CameraFileKind::PhotronCihx));
        assert_eq!(CameraFileKind::of("_config.xsv"), Some(CameraFileKind::IdtXsv));
        assert_eq!(CameraFileKind::of("_config.mii"), Some(CameraFileKind::IdtMii));
        assert_eq!(CameraFileKind::of("frame_0001.png"), None);
        assert_eq!(stem_of("run1_config.xsv", CameraFileKind::IdtXsv), "run1");
        assert_eq!(stem_of("_config.xsv", CameraFileKind::IdtXsv), "");
        assert_eq!(stem_of("C001H001S0001.cih", CameraFileKind::PhotronCih), "C001H001S0001");
    }

    #[test]
    fn key_values_ignore_case_spacing_and_comments() {
        assert_eq!(key_value("Record Rate(fps) : 5000", ':'), Some(("recordrate(fps)".into(), "5000")));
        assert_eq!(key_value("  time : 12:30:01", ':'), Some(("time".into(), "12:30:01")));
        assert_eq!(key_value("#Camera Information", ':'), None);
        assert_eq!(key_value("", ':'), None);
        assert_eq!(section_name(" [Acquisition] "), Some("acquisition".into()));
    }
}
