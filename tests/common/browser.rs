//! Headless Chromium for the page and picture tests: where it is, a run of it on one page, and
//! what the tests read back: the JSON a page's script leaves in the dumped DOM, and screenshots.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Long enough for a report page with its pictures embedded.
pub const PAGE_LIMIT: Duration = Duration::from_secs(60);

/// Chromium's binary, when installed (`.ci/run` installs Debian's `chromium`).
pub fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
}

/// Chromium's binary; without it, `None` after printing that `what` is skipped and why.
pub fn chromium_or_skip(what: &str) -> Option<PathBuf> {
    let bin = chromium();
    if bin.is_none() {
        eprintln!("SKIPPED {what}: no chromium at /usr/bin/chromium (apt-get install chromium)");
    }
    bin
}

/// `file://` and the path.
pub fn file_url(path: &Path) -> String {
    format!("file://{}", path.display())
}

/// Chromium headless on `url` with `extra` flags (`--dump-dom`, `--screenshot=...`), in a fresh
/// profile, killed after `timeout`: its stdout. The flags keep it off the closed network.
pub fn run(bin: &Path, extra: &[String], url: &str, timeout: Duration) -> String {
    let profile = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromium");
    // Read stdout while waiting: a dumped DOM, pictures included, is larger than the pipe's buffer.
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut buf = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut buf).map(|_| buf).unwrap_or_default()
    });
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > timeout {
            let _ = child.kill();
            panic!("chromium did not finish within {} s", timeout.as_secs());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    reader.join().unwrap()
}

/// The DOM of the page at `path` after its scripts ran, in a window of `window` (`"1280,900"`)
/// or Chromium's default.
pub fn dump_dom(bin: &Path, path: &Path, window: Option<&str>, timeout: Duration) -> String {
    let mut flags = vec!["--dump-dom".to_string()];
    flags.extend(window.map(|w| format!("--window-size={w}")));
    run(bin, &flags, &file_url(path), timeout)
}

/// Text as a person reads it, HTML's escapes undone (a no-break space as a space).
pub fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
        .replace("&nbsp;", " ")
}

/// The JSON a page's script wrote into its `<pre id="ID">` (attributes allowed), from a dumped
/// DOM.
pub fn pre_json(dom: &str, id: &str) -> serde_json::Value {
    let at =
        dom.find(&format!("<pre id=\"{id}\"")).unwrap_or_else(|| panic!("no <pre id=\"{id}\"> in the DOM"));
    let start = at + dom[at..].find('>').unwrap() + 1;
    let text = unescape(&dom[start..start + dom[start..].find("</pre>").unwrap()]);
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("<pre id=\"{id}\"> not filled ({e}): {text}"))
}

/// `html` written as `name` beside the files it loads (in `dir`), opened, and removed again:
/// the JSON its script left in `<pre id="ID">`.
pub fn probe(
    bin: &Path,
    dir: &Path,
    name: &str,
    html: &str,
    id: &str,
    window: Option<&str>,
) -> serde_json::Value {
    let page = dir.join(format!("probe-{}-{name}.html", std::process::id()));
    std::fs::write(&page, html).unwrap();
    let dom = dump_dom(bin, &page, window, PAGE_LIMIT);
    let _ = std::fs::remove_file(&page);
    pre_json(&dom, id)
}

/// A screenshot of the page or picture at `path`, `width` × `height` px, written to `shot`: the
/// picture, its size checked.
pub fn screenshot(
    bin: &Path,
    path: &Path,
    shot: &Path,
    (width, height): (u32, u32),
    timeout: Duration,
) -> image::RgbImage {
    let _ = std::fs::remove_file(shot);
    run(
        bin,
        &[format!("--screenshot={}", shot.display()), format!("--window-size={width},{height}")],
        &file_url(path),
        timeout,
    );
    let png = image::open(shot).expect("a PNG screenshot").to_rgb8();
    assert_eq!((png.width(), png.height()), (width, height), "{}", shot.display());
    png
}
