//! Small fixture data for the onset and report tests, written into a temporary folder, and
//! headless Chromium for the page and screenshot tests ([`browser`]).
#![allow(dead_code)]

pub mod browser;

use std::fs;
use std::path::{Path, PathBuf};

pub const OUTCOMES_HEADER: &str = "run_id,video,particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,\
surface_tension_n_m,impact_speed_m_s,impact_speed_err_m_s,particle_weber,stokes,splashed,ejected_count,bounced,\
ep_over_ek,max_rise_m,status,error";

/// Expected content of the fixture, counted by hand from the rows below.
pub struct Expected;
impl Expected {
    /// Measured runs that splashed: P2/water 1 + 2 + 3, P2/glycerol 2 + 3.
    pub const SPLASH: usize = 11;
    /// ... that did not: P2/water 3 + 2 + 1, P2/glycerol 3 + 1.
    pub const NO_SPLASH: usize = 10;
    /// Bounces: P3 in silicone oil, 3 at 0.5 m/s and 3 at 1.0 m/s.
    pub const BOUNCE: usize = 6;
    /// Onsets with a bracket: P2/water and P2/glycerol.
    pub const ONSETS: usize = 2;
    /// Onset groups: P2/water, P2/glycerol, P3/oil.
    pub const GROUPS: usize = 3;
    /// Probability plots (images on the page): the groups with splash verdicts.
    pub const PROBABILITY_PLOTS: usize = 2;
}

#[allow(clippy::too_many_arguments)]
fn row(
    id: &str,
    p: &str,
    l: &str,
    r: f64,
    rho: f64,
    mu: f64,
    sigma: f64,
    u: f64,
    splashed: &str,
    bounced: &str,
    e: &str,
) -> String {
    format!("{id},{id}.cine,{p},{l},{r},{rho},{mu},{sigma},{u},0.01,,,{splashed},,{bounced},{e},,ok,\n")
}

/// The outcomes table: returns its path.
pub fn write_outcomes(dir: &Path, header: &str) -> PathBuf {
    let mut s = format!("{header}\n");
    let mut n = 0;
    let mut id = || {
        n += 1;
        format!("run{n:03}")
    };
    // P2 in water: 1.0 m/s 0/3, 1.2 m/s 1/3, 1.4 m/s 2/3, 1.6 m/s 3/3.
    for (u, k) in [(1.0, 0), (1.2, 1), (1.4, 2), (1.6, 3)] {
        for j in 0..3 {
            let sp = if j < k { "true" } else { "false" };
            s += &row(&id(), "P2", "water", 138e-6, 3840.0, 1e-3, 0.072, u, sp, "false", "");
        }
    }
    // P2 in 85 wt% glycerol: 2.0 m/s 0/3, 2.5 m/s 2/3, 3.0 m/s 3/3.
    for (u, k) in [(2.0, 0), (2.5, 2), (3.0, 3)] {
        for j in 0..3 {
            let sp = if j < k { "true" } else { "false" };
            s += &row(&id(), "P2", "glycerol-85wt", 138e-6, 3840.0, 0.109, 0.0652, u, sp, "false", "");
        }
    }
    // P3 in 1055 mPa·s silicone oil, side views: bounces with E_p/E_k, no splash verdict.
    for (u, es) in [(0.5, [0.10, 0.14, 0.12]), (1.0, [0.06, 0.08, 0.07])] {
        for e in es {
            s += &row(
                &id(),
                "P3",
                "silicone-oil-1055",
                362e-6,
                3930.0,
                1.055,
                0.0212,
                u,
                "",
                "true",
                &e.to_string(),
            );
        }
    }
    s += "run999,bad.cine,P2,water,138e-6,3840,1e-3,0.072,1.0,,,,,,,,,failed,no drop found\n";
    let p = dir.join("outcomes.csv");
    fs::write(&p, s).unwrap();
    p
}

fn write_run(dir: &Path, summary: &str, timeseries: Option<&str>) {
    fs::create_dir_all(dir).unwrap();
    fs::write(dir.join("summary.json"), summary).unwrap();
    if let Some(t) = timeseries {
        fs::write(dir.join("timeseries.csv"), t).unwrap();
    }
}

fn summary(extra: &str) -> String {
    format!(
        r#"{{"particles": 160, "dimensions": 2, "effects": ["hertz", "lubrication"], "steps": 1000, "dt_s": 1e-7,
 "limiting_effect": "contact", "wall_time_s": 1.5, "particle_steps_per_s": 1e5, {extra}}}"#
    )
}

/// Timeseries with `n` rows; an extra text column to be tolerated.
pub fn timeseries(n: usize) -> String {
    let mut t = String::from(
        "time_s,com_z_m,com_vz_m_s,kinetic_energy_j,elastic_energy_j,dissipated_energy_j,phase\n",
    );
    for i in 0..n {
        let time = i as f64 * 1e-4;
        let z = 2.35e-3 + (0.5 - time * 1e3).abs() * 1e-3;
        t += &format!(
            "{time},{z},0.0,{},{},{},impact\n",
            1e-6 * (-(i as f64) / 5.0).exp(),
            1e-7,
            1e-6 * (1.0 - (-(i as f64) / 5.0).exp())
        );
    }
    t
}

/// Simulated runs: a sweep with two wall-drag values (4 restored-energy runs each, two of them
/// with a timeseries) and a splash series of three runs. Returns the sweep folder.
pub const SIM_ENERGY_POINTS_PER_BETA: usize = 4;
pub const SIM_SPLASH: usize = 1;
pub const SIM_NO_SPLASH: usize = 2 + 2 * SIM_ENERGY_POINTS_PER_BETA;
pub const TIMESERIES_ROWS: usize = 20;
pub fn write_sweep(dir: &Path) -> PathBuf {
    let sweep = dir.join("sweep");
    for (bi, beta) in [0.5, 1.0].iter().enumerate() {
        for (i, (st, e)) in [(0.1, 0.2), (0.3, 0.12), (1.0, 0.05), (3.0, 0.01)].iter().enumerate() {
            let e = e * (1.0 - 0.4 * bi as f64);
            let s = summary(&format!(
                r#""restored_energy_ratio": {e}, "ejected_count": 0, "splashed": false, "bounced": true,
 "stokes": {st}, "particle_weber": 500.0, "wall_drag_beta": {beta}, "particle": "P3", "liquid": "silicone-oil-1055""#
            ));
            let ts = if bi == 0 && i < 2 { Some(timeseries(TIMESERIES_ROWS)) } else { None };
            write_run(&sweep.join(format!("beta{beta}")).join(format!("st{st}")), &s, ts.as_deref());
        }
    }
    for (we, sp) in [(5.0, false), (10.0, false), (20.0, true)] {
        let s = summary(&format!(
            r#""restored_energy_ratio": null, "ejected_count": {}, "splashed": {sp}, "bounced": false,
 "stokes": {}, "particle_weber": {we}, "wall_drag_beta": 1.0, "particle": "P2", "liquid": "water""#,
            if sp { 3 } else { 0 },
            117.76 * (we / 7.36f64).sqrt()
        ));
        write_run(&sweep.join(format!("splash_we{we}")), &s, None);
    }
    sweep
}

pub const ANALYSIS_ROWS: usize = 15;
/// An analysis run folder with frames.csv.
pub fn write_analysis(dir: &Path) -> PathBuf {
    let d = dir.join("analysis_run001");
    fs::create_dir_all(&d).unwrap();
    let mut t = String::from("frame,time_s,com_y_px,height_m\n");
    for i in 0..ANALYSIS_ROWS {
        t += &format!("{i},{},{},{}\n", i as f64 / 6200.0, 100 + i, 2.3e-3 + 1e-5 * i as f64);
    }
    fs::write(d.join("frames.csv"), t).unwrap();
    d
}
