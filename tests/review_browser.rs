//! `analyze`'s `review.html` end to end: a synthetic splash film wider than the page's pictures
//! (so they are scaled down), with a region of interest and a held still, analysed through the
//! binary; the page is opened in headless Chromium, where a script walks the slider to the impact
//! frame and reads the overlay back. The browser part skips, printing why, when Chromium is
//! absent.

use assert_cmd::Command;
use splashlab::video::synth::{BallisticDrop, Ejection, ImpactOutcome, SynthCamera};
use splashlab::video::{write_video, FrameSource, VideoFormat};
use splashlab::view::View;
use std::path::{Path, PathBuf};
use std::time::Duration;

mod common;
use common::browser;

/// Chromium's time for one page: the review page embeds every picture.
const CHROMIUM_LIMIT: Duration = Duration::from_secs(90);

const WIDTH: u32 = 560;
const HEIGHT: u32 = 300;
/// The frame after which the film repeats a frame (a held still), so there is a warning to show.
const HELD: usize = 36;

/// A side-view splash, 560 × 300 px, two particles ejected, one frame held twice.
fn write_film(path: &Path) -> usize {
    let cam = SynthCamera {
        fps: 3000.0,
        seed: 23,
        plate_y_px: 260.5,
        ..SynthCamera::new(View::Side, WIDTH, HEIGHT)
    };
    let ej = |speed_m_s, angle_deg| Ejection { speed_m_s, angle_deg, radius_px: 2.0 };
    let drop = BallisticDrop {
        impact_speed_m_s: 0.5,
        frames_before_impact: 24,
        frames_after_impact: 16,
        impact_phase: 0.37,
        outcome: ImpactOutcome::Splash {
            final_height_fraction: 0.6,
            spreading_time_s: 2e-3,
            ejections: vec![ej(0.6, 40.0), ej(0.8, 145.0)],
        },
        ..BallisticDrop::default()
    };
    let mut video = drop.video(&cam);
    let mut frames: Vec<_> = (0..video.len()).map(|i| video.read_frame(i).unwrap()).collect();
    frames.insert(HELD + 1, frames[HELD].clone());
    let n = frames.len();
    let mut info = video.info().clone();
    info.frame_count = n;
    write_video(path, VideoFormat::Tiff, &info, frames).unwrap();
    n
}

/// The page's own URL-free check: nothing is fetched from elsewhere.
fn assert_self_contained(html: &str) {
    for bad in ["<script src", "<link", "https://", "@import", "url(http"] {
        assert!(!html.contains(bad), "the page refers to something outside it: {bad}");
    }
    for (i, _) in html.match_indices("http://") {
        assert!(html[i..].starts_with("http://www.w3.org/2000/svg"), "a link out of the page at byte {i}");
    }
}

fn attr<'a>(html: &'a str, id: &str, name: &str) -> &'a str {
    let at = html.find(&format!("id=\"{id}\"")).unwrap_or_else(|| panic!("no element #{id}"));
    let tag_start = html[..at].rfind('<').unwrap();
    let tag = &html[tag_start..tag_start + html[tag_start..].find('>').unwrap()];
    let key = format!(" {name}=\"");
    let v = tag.find(&key).unwrap_or_else(|| panic!("#{id} has no {name}")) + key.len();
    &tag[v..v + tag[v..].find('"').unwrap()]
}

/// Walk the slider from the first embedded frame to `target` one step at a time (as a user
/// dragging it would), check the buttons and the arrow keys, and write what the overlay shows
/// into `<pre id="test-result">`.
fn walker(target: usize, last: usize) -> String {
    format!(
        r#"<script>
window.addEventListener('load', function () {{
  var $ = function (id) {{ return document.getElementById(id); }};
  var slider = $('slider'), frame = function () {{ return Number(document.body.getAttribute('data-frame')); }};
  var visible = function (el) {{ return el.style.display !== 'none'; }};
  var steps = 0;
  for (var i = 0; i <= Number(slider.max); i++) {{
    slider.value = String(i);
    slider.dispatchEvent(new Event('input'));
    steps++;
    if (frame() >= {target}) break;
  }}
  var at = frame();
  $('next').click();
  var after_next = frame();
  $('prev').click();
  document.dispatchEvent(new KeyboardEvent('keydown', {{ key: 'ArrowRight' }}));
  var after_right = frame();
  document.dispatchEvent(new KeyboardEvent('keydown', {{ key: 'ArrowLeft' }}));
  var com = $('com'), marker = $('plot-marker');
  var point = Array.prototype.slice.call(document.querySelectorAll('#plot g.series .point')).filter(function (p) {{
    var t = p.querySelector('title'); return t && t.textContent.indexOf('frame ' + {target} + ' (') >= 0;
  }})[0];
  var result = {{
    frame: frame(), at: at, after_next: after_next, after_right: after_right, steps: steps,
    label: $('frame-label').textContent, status: $('frame-status').textContent,
    com_shown: visible(com), cx: Number(com.getAttribute('cx')), cy: Number(com.getAttribute('cy')),
    outline_vertices: visible($('outline')) ? $('outline').getAttribute('points').split(' ').length : 0,
    marker_shown: visible(marker), marker: [Number(marker.getAttribute('cx')), Number(marker.getAttribute('cy'))],
    point: point ? [Number(point.getAttribute('cx')), Number(point.getAttribute('cy'))] : null,
    warnings: document.querySelectorAll('#warnings li.warning').length,
    errors: window.__errors
  }};
  // The last embedded frame: every ejected track drawn up to it.
  slider.value = String({last});
  slider.dispatchEvent(new Event('input'));
  result.ejected_drawn = Array.prototype.slice.call(document.querySelectorAll('polyline.track.ejected')).filter(function (l) {{
    return visible(l) && l.getAttribute('points').split(' ').length >= 2;
  }}).length;
  var img = $('frame-img');
  img.decode().then(function () {{
    result.image = [img.naturalWidth, img.naturalHeight];
  }}, function (e) {{ result.image = String(e); }}).then(function () {{
    var pre = document.createElement('pre');
    pre.id = 'test-result';
    pre.textContent = JSON.stringify(result);
    document.body.appendChild(pre);
  }});
}});
</script>"#
    )
}

#[test]
fn review_page_scrubs_to_the_impact_frame_with_the_overlay_where_frames_csv_says() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("splash.tif");
    let n = write_film(&video);
    let out = dir.path().join("a");
    Command::cargo_bin("splashlab")
        .unwrap()
        .arg("analyze")
        .arg(&video)
        .args(["--view", "side", "--scale-um-per-px", "20", "--roi", "40,0,520,300", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let impact = summary["impact_frame"].as_u64().expect("an impact frame") as usize;
    let warnings = summary["warnings"].as_array().unwrap();
    assert!(warnings.iter().any(|w| w.as_str().unwrap().contains("held stills")), "{warnings:?}");
    let ejected = summary["ejected_count"].as_u64().unwrap() as usize;
    assert!(ejected >= 1, "{summary}");

    // frames.csv: the centre of mass at impact.
    let mut rdr = csv::Reader::from_path(out.join("frames.csv")).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let row = rdr.records().map(|r| r.unwrap()).find(|r| r[col("frame")] == impact.to_string()).unwrap();
    let (com_x, com_y): (f64, f64) =
        (row[col("com_x_px")].parse().unwrap(), row[col("com_y_px")].parse().unwrap());

    let html = std::fs::read_to_string(out.join("review.html")).unwrap();
    assert_self_contained(&html);
    println!("review.html: {} bytes for {n} frames", html.len());
    // Pictures: the longer side 480 px, the same scale for the overlay.
    let (iw, ih) = (480.0, (HEIGHT as f64 * 480.0 / WIDTH as f64).round());
    assert_eq!(attr(&html, "overlay", "viewBox"), format!("0 0 {iw} {ih}"));
    let (sx, sy) = (iw / WIDTH as f64, ih / HEIGHT as f64);
    let embedded: Vec<usize> =
        attr(&html, "embedded", "data-frames").split(',').map(|k| k.parse().unwrap()).collect();
    assert_eq!(embedded, (0..n).collect::<Vec<_>>(), "a short film is embedded whole");
    assert_eq!(
        html.matches("data:image/png;base64,").count(),
        n + 1,
        "each frame once, and the first one shown"
    );
    assert_eq!(html.matches("<li class=\"warning\">").count(), warnings.len());
    assert!(html.contains("id=\"roi\""));
    assert!(html.contains("id=\"plate\""));

    let Some(bin) = browser::chromium_or_skip("the browser part") else { return };
    // The page with the walking script added, beside it.
    let page = html
        .replacen(
            "<head>",
            "<head><script>window.__errors=[];window.addEventListener('error',function(e){\
             window.__errors.push(String(e.message||e.type))},true);</script>",
            1,
        )
        .replacen("</body>", &format!("{}</body>", walker(impact, embedded.len() - 1)), 1);
    let test_page = out.join("review-walk.html");
    std::fs::write(&test_page, page).unwrap();
    let dom = browser::dump_dom(&bin, &test_page, None, CHROMIUM_LIMIT);
    let r = browser::pre_json(&dom, "test-result");
    println!("{r:#}");
    assert_eq!(r["errors"].as_array().unwrap().len(), 0, "script errors: {}", r["errors"]);
    assert_eq!(r["at"], impact as u64, "the slider reached the impact frame");
    assert_eq!(r["steps"], impact as u64 + 1);
    assert_eq!(r["after_next"], impact as u64 + 1);
    assert_eq!(r["after_right"], impact as u64 + 1);
    assert_eq!(r["frame"], impact as u64, "prev and the left arrow come back");
    assert!(r["label"].as_str().unwrap().starts_with(&format!("frame {impact} ")), "{}", r["label"]);
    assert!(r["status"].as_str().unwrap().contains("on the plate"), "{}", r["status"]);
    // The overlay's centre of mass is frames.csv's, scaled as the picture is.
    assert_eq!(r["com_shown"], true);
    let (want_x, want_y) = ((com_x + 0.5) * sx, (com_y + 0.5) * sy);
    let (cx, cy) = (r["cx"].as_f64().unwrap(), r["cy"].as_f64().unwrap());
    assert!(
        (cx - want_x).abs() <= 1.0 && (cy - want_y).abs() <= 1.0,
        "({cx}, {cy}) against ({want_x}, {want_y})"
    );
    assert!(r["outline_vertices"].as_u64().unwrap() >= 4, "no outline drawn");
    // The h(t) marker sits on the plotted point of that frame.
    assert_eq!(r["marker_shown"], true);
    let (m, p) = (&r["marker"], &r["point"]);
    for k in 0..2 {
        assert!(
            (m[k].as_f64().unwrap() - p[k].as_f64().unwrap()).abs() < 0.5,
            "marker {m} against point {p}"
        );
    }
    assert_eq!(r["warnings"], warnings.len() as u64);
    assert_eq!(r["ejected_drawn"], ejected as u64);
    assert_eq!(r["image"], serde_json::json!([iw as u64, ih as u64]));

    // A screenshot of the page as it opens (at the impact frame), and the page, for people; kept
    // under target/.
    let keep = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("review-browser");
    std::fs::create_dir_all(&keep).unwrap();
    std::fs::copy(out.join("review.html"), keep.join("review.html")).unwrap();
    let shot = keep.join("review.png");
    browser::screenshot(&bin, &keep.join("review.html"), &shot, (1400, 1000), CHROMIUM_LIMIT);
    eprintln!("screenshot: {}", shot.display());
}
