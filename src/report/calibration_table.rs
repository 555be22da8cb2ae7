//! The report's calibration section: `calibration.json` (as `splashlab calibrate` writes it, or
//! any JSON object) as tables with named columns and numbers at their precision, never as raw
//! JSON. The result's scalars are one table (quantity, value); each target is a row of a second
//! (target, St, onset reached and its 95 % interval, method, whether the target is inside); the
//! splash probabilities behind each onset a third. Keys the page does not know keep their own
//! name; nested values that fit no table are left to the file, which the page names.

use crate::readable::{short, sig, to_interval};
use crate::svg::esc;
use serde_json::{Map, Value};
use std::fmt::Write as _;

/// A person's name for a key of `calibration.json`, with its unit.
fn label(key: &str) -> String {
    match key {
        "alpha" => "α (bridge strength)".into(),
        "s_c_over_r" => "s_c / r_p (bridge cut-off)".into(),
        "s_c_fitted" => "s_c fitted".into(),
        "method" => "search method".into(),
        "termination" => "why the search stopped".into(),
        "converged" => "converged".into(),
        "status" => "status".into(),
        "evaluations" => "search evaluations".into(),
        "simulations" => "simulations run".into(),
        "simulations_per_evaluation" => "simulations per evaluation".into(),
        "wall_time_s" => "wall time (s)".into(),
        "seeds" => "seeds of the search".into(),
        "fresh_seeds" => "seeds of the re-measurement".into(),
        // Files written before the rename call We_p `we_p`.
        "particle_weber" | "we_p" => "We_p run".into(),
        "onset_particle_weber" | "onset_we_p" => "onset We_p*".into(),
        "old_names" => "old field names in the file".into(),
        other => other.replace('_', " "),
    }
}

/// A number as a person reads it: counts as integers, the rest to 4 significant figures.
fn number(key: &str, v: f64) -> String {
    let count = ["evaluations", "simulations", "simulations_per_evaluation", "runs", "splashes", "seed"]
        .iter()
        .any(|k| key == *k || key.ends_with("_count"));
    if count && v.fract() == 0.0 {
        format!("{v:.0}")
    } else if key.ends_with("wall_time_s") {
        sig(v, 3)
    } else {
        short(v, 4)
    }
}

fn boolean(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// A list of numbers: consecutive integers as a range (`1–8`), others rounded and joined; a
/// list of sentences joined.
fn list(key: &str, items: &[Value]) -> Option<String> {
    if let Some(texts) = items.iter().map(|v| v.as_str()).collect::<Option<Vec<_>>>() {
        return Some(texts.join("; "));
    }
    let nums: Vec<f64> = items.iter().map(|v| v.as_f64()).collect::<Option<Vec<_>>>()?;
    let ints = nums.iter().all(|v| v.fract() == 0.0);
    if ints && nums.len() > 2 && nums.windows(2).all(|w| w[1] == w[0] + 1.0) {
        return Some(format!("{:.0}–{:.0}", nums[0], nums[nums.len() - 1]));
    }
    Some(nums.iter().map(|v| number(key, *v)).collect::<Vec<_>>().join(", "))
}

/// A scalar (or a list of numbers) as text; `None` for what needs a table of its own.
fn scalar(key: &str, v: &Value) -> Option<String> {
    match v {
        Value::Null => Some("—".into()),
        Value::Bool(b) => Some(boolean(*b).into()),
        Value::Number(n) => n.as_f64().map(|x| number(key, x)),
        Value::String(s) => Some(s.replace('_', " ")),
        Value::Array(a) => list(key, a),
        Value::Object(_) => None,
    }
}

/// A number of an object, JSON's `null` and the strings `inf` as infinities allowed.
fn f(o: &Map<String, Value>, key: &str) -> Option<f64> {
    match o.get(key)? {
        Value::Number(n) => n.as_f64(),
        Value::String(s) if s.eq_ignore_ascii_case("inf") || s.eq_ignore_ascii_case("infinity") => {
            Some(f64::INFINITY)
        }
        _ => None,
    }
}

/// A Weber number of an object under its name (`onset_particle_weber`) or, in files written
/// before the rename, its old one (`onset_we_p`).
fn weber(o: &Map<String, Value>, key: &str) -> Option<f64> {
    f(o, key).or_else(|| f(o, &key.replace("particle_weber", "we_p")))
}

/// `x (lo – hi)` with `x` and its ends to the precision of the interval.
fn with_interval(x: f64, lo: Option<f64>, hi: Option<f64>) -> String {
    match (lo, hi) {
        (Some(lo), Some(hi)) => {
            let end = |v: f64| if v.is_finite() { to_interval(v, lo, hi) } else { sig(v, 3) };
            format!("{} ({} – {})", to_interval(x, lo, hi), end(lo), end(hi))
        }
        _ => sig(x, 3),
    }
}

/// The section, `source` being the file's path as the page shows it.
pub fn section(calibration: &Value, source: &str) -> String {
    let mut s = format!(
        "<h2 id=\"calibration\">Calibration</h2><p>From <code>{0}</code> (the file keeps full precision).</p>",
        esc(source)
    );
    let Some(obj) = calibration.as_object() else {
        let _ =
            write!(s, "<p class=\"warn\">The calibration file is not a JSON object: nothing to show.</p>");
        return s;
    };
    // The fitted α to its interval, when the file gives one.
    let alpha_interval = match (f(obj, "alpha_low"), f(obj, "alpha_high")) {
        (Some(lo), Some(hi)) => Some((lo, hi)),
        _ => obj.get("alpha_interval").and_then(|v| v.as_array()).and_then(|a| match a.as_slice() {
            [lo, hi] => Some((lo.as_f64()?, hi.as_f64()?)),
            _ => None,
        }),
    };
    let _ = write!(s, "<table id=\"calibration-result\"><tr><th>quantity</th><th>value</th></tr>");
    let mut tables: Vec<(&String, &Vec<Value>)> = vec![];
    for (k, v) in obj {
        if matches!(k.as_str(), "alpha_low" | "alpha_high" | "alpha_interval") {
            continue;
        }
        let text = match (k.as_str(), v) {
            ("alpha", Value::Number(n)) => {
                let a = n.as_f64().unwrap_or(f64::NAN);
                match alpha_interval {
                    Some((lo, hi)) => with_interval(a, Some(lo), Some(hi)),
                    None => sig(a, 3),
                }
            }
            (_, Value::Array(a)) if a.iter().all(|x| x.is_object()) && !a.is_empty() => {
                tables.push((k, a));
                continue;
            }
            _ => match scalar(k, v) {
                Some(t) => t,
                None => "(nested: in the file)".into(),
            },
        };
        let _ = write!(s, "<tr><th>{}</th><td>{}</td></tr>", esc(&label(k)), esc(&text));
    }
    let _ = write!(s, "</table>");
    for (key, rows) in tables {
        if key == "targets" {
            targets(&mut s, rows);
        } else {
            generic_table(&mut s, key, rows);
        }
    }
    s
}

/// The targets, as `calibrate` writes them, and the splash probabilities behind each onset.
fn targets(s: &mut String, rows: &[Value]) {
    let _ = write!(
        s,
        "<h3>Targets</h3><table id=\"calibration-targets\"><tr><th>target</th><th>target We_p*</th><th>St</th>\
         <th>onset We_p* reached (95 % interval)</th><th>method</th><th>target inside the interval</th></tr>"
    );
    for (i, t) in rows.iter().enumerate() {
        let Some(o) = t.as_object() else { continue };
        let name =
            o.get("name").and_then(|v| v.as_str()).map(|n| n.to_string()).unwrap_or(format!("target {i}"));
        let target = weber(o, "target_particle_weber").map(|v| short(v, 4)).unwrap_or_else(|| "—".into());
        let onset = weber(o, "onset_particle_weber")
            .map(|x| {
                with_interval(x, weber(o, "onset_particle_weber_low"), weber(o, "onset_particle_weber_high"))
            })
            .unwrap_or_else(|| "—".into());
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&name),
            target,
            f(o, "stokes").map(|v| sig(v, 3)).unwrap_or_else(|| "—".into()),
            esc(&onset),
            esc(&o.get("onset_method").and_then(|v| v.as_str()).unwrap_or("—").replace('_', " ")),
            o.get("target_within_interval").and_then(|v| v.as_bool()).map(boolean).unwrap_or("—"),
        );
    }
    let _ = write!(s, "</table>");
    for (i, t) in rows.iter().enumerate() {
        let Some(points) = t.get("points").and_then(|p| p.as_array()).filter(|p| !p.is_empty()) else {
            continue;
        };
        let name =
            t.get("name").and_then(|v| v.as_str()).map(|n| n.to_string()).unwrap_or(format!("target {i}"));
        let _ = write!(
            s,
            "<p>Splash probability at the fitted point, {} (fresh seeds):</p><table class=\"calibration-points\">\
             <tr><th>We_p</th><th>St</th><th>runs</th><th>splashed</th><th>N_S/N</th></tr>",
            esc(&name)
        );
        for p in points {
            let Some(o) = p.as_object() else { continue };
            let g = |k: &str, digits: usize| f(o, k).map(|v| short(v, digits)).unwrap_or_else(|| "—".into());
            let _ = write!(
                s,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                weber(o, "particle_weber").map(|v| short(v, 4)).unwrap_or_else(|| "—".into()),
                f(o, "stokes").map(|v| sig(v, 3)).unwrap_or_else(|| "—".into()),
                g("runs", 6),
                g("splashes", 6),
                g("probability", 3)
            );
        }
        let _ = write!(s, "</table>");
    }
}

/// Any other list of objects: one column per scalar key, in the order first seen.
fn generic_table(s: &mut String, key: &str, rows: &[Value]) {
    let mut columns: Vec<&String> = vec![];
    for r in rows {
        for (k, v) in r.as_object().into_iter().flatten() {
            if !v.is_object() && !columns.contains(&k) {
                columns.push(k);
            }
        }
    }
    let _ = write!(s, "<h3>{}</h3><table class=\"calibration-list\"><tr>", esc(&label(key)));
    for c in &columns {
        let _ = write!(s, "<th>{}</th>", esc(&label(c)));
    }
    let _ = write!(s, "</tr>");
    for r in rows {
        let _ = write!(s, "<tr>");
        for c in &columns {
            let text = r.get(c.as_str()).and_then(|v| scalar(c, v)).unwrap_or_else(|| "—".into());
            let _ = write!(s, "<td>{}</td>", esc(&text));
        }
        let _ = write!(s, "</tr>");
    }
    let _ = write!(s, "</table>");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibrate_result_becomes_named_tables_at_their_precision() {
        // As `calibrate` writes it, and as it wrote it before We_p was named `particle_weber`.
        let old = r#"{"alpha": 50.83946558403039, "s_c_over_r": 0.3, "converged": false, "method": "brent_root",
                "targets": [{"name": "P2 in water", "target_we_p": 14.0, "stokes": 162.41379251775382,
                  "onset_we_p": 9.899494936611667, "onset_we_p_low": 6.924567043156159,
                  "onset_we_p_high": 14.15250937556558, "onset_method": "logistic", "target_within_interval": true,
                  "points": [{"we_p": 27.999999999999996, "stokes": 229.68778809505739, "runs": 8, "splashes": 8,
                    "probability": 1.0}]}],
                "evaluations": 10, "wall_time_s": 81.512624037, "seeds": [1,2,3,4,5,6,7,8],
                "we_p": [3.5, 6.999999999999999, 13.999999999999996, 27.999999999999996]}"#;
        for text in [old.replace("we_p", "particle_weber"), old.to_string()] {
            let json: Value = serde_json::from_str(&text).unwrap();
            let s = section(&json, "run/calibration.json");
            assert!(s.contains("<th>α (bridge strength)</th><td>50.8</td>"), "{s}");
            assert!(
                s.contains("<tr><td>P2 in water</td><td>14</td><td>162</td><td>9.9 (6.9 – 14.2)</td>"),
                "{s}"
            );
            assert!(
                s.contains("<th>We_p run</th><td>3.5, 7, 14, 28</td>") && s.contains("<td>1–8</td>"),
                "{s}"
            );
            assert!(s.contains("<td>28</td><td>230</td><td>8</td><td>8</td><td>1</td>"), "{s}");
            assert!(
                s.contains("<td>81.5</td>") && s.contains("<td>no</td>") && s.contains("brent root"),
                "{s}"
            );
            for raw in ["{", "[", "\"alpha\"", "50.839", "27.99"] {
                assert!(!s.contains(raw), "raw JSON `{raw}` on the page: {s}");
            }
        }
        // With an interval for α, α is given to it.
        let json: Value =
            serde_json::from_str(r#"{"alpha": 50.83946, "alpha_low": 50.1, "alpha_high": 51.5}"#).unwrap();
        assert!(section(&json, "c.json").contains("<td>50.84 (50.10 – 51.50)</td>"));
    }
}
