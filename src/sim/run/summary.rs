//! What a run reports: `summary.json` (the energy budget, the splash, the solver's statistics,
//! warnings) and the LAMMPS-style end-of-run block.

use crate::sim::integrate::{SolverStats, Timing};
use crate::sim::packing::PackingReport;
use serde::{Deserialize, Serialize};

/// An effect that was off, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectOff {
    /// Effect name.
    pub effect: String,
    /// Why it was off.
    pub reason: String,
}

/// The energy budget at the end (J).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    /// Kinetic + elastic + stored energy at t = 0.
    pub initial_j: f64,
    /// Kinetic energy at the end.
    pub final_kinetic_j: f64,
    /// Elastic energy at the end.
    pub final_elastic_j: f64,
    /// Dissipated by the dry-limit dashpot.
    pub dissipated_dashpot_j: f64,
    /// Dissipated by lubrication.
    pub dissipated_lubrication_j: f64,
    /// Surface energy released by capillary bridges that formed after the start.
    pub dissipated_bridge_formation_j: f64,
    /// Surface energy the capillary bridges hold at the end (their potential is minus this).
    pub final_capillary_j: f64,
    /// Work done by gravity.
    pub gravity_work_j: f64,
    /// The largest |balance − initial| over the run, relative to initial + |gravity work|.
    pub max_balance_error_ratio: f64,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `"ok"`, or `"warnings"` when the run finished but [`warnings`](Summary::warnings) says
    /// where its results may not be what the scene asked (a drag solve stopped unconverged, a
    /// contact overlapped beyond the range of the Hertz law, `sim::overlap_limits`).
    #[serde(default = "ok_status")]
    pub status: String,
    /// What the run could not do as asked, one sentence each (the command prints them).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// How the run differed from what was asked without changing its results, one sentence
    /// each (fewer threads than asked for: the results are the same bits on any count).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Fields the scene gave under an old name, each with the name it has now (the results are
    /// those of the new name; the command prints them as warnings).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub old_names: Vec<String>,
    /// Number of particles.
    pub particles: usize,
    /// 2 or 3.
    pub dimensions: u32,
    /// Effects that were on.
    pub effects: Vec<String>,
    /// Effects that were off, with the reason.
    pub effects_off: Vec<EffectOff>,
    /// Steps taken.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// The effect whose limit set dt.
    pub limiting_effect: String,
    /// The accuracy preset the numerics came from (`numerics.preset`; explicit fields override it).
    #[serde(default)]
    pub numerics_preset: crate::sim::preset::Preset,
    /// Wall-clock time of the run (s): the loop, from t = 0 to the end.
    pub wall_time_s: f64,
    /// Wall-clock time of the set-up before it (s): packing the drop, the first neighbour list
    /// and forces. Not in `wall_time_s`: for a large drop it is minutes of its own.
    #[serde(default)]
    pub setup_wall_time_s: f64,
    /// particles × steps / wall time.
    pub particle_steps_per_s: f64,
    /// (largest upward centre-of-mass velocity after the first wall contact / U₀)².
    pub restored_energy_ratio: f64,
    /// Largest upward centre-of-mass velocity after impact (m/s).
    pub max_upward_com_velocity_m_s: f64,
    /// Time of the first wall contact (s), null if none.
    pub impact_time_s: Option<f64>,
    /// Ejected particles (the rule of `sim::ejection`, shared with the video analysis).
    pub ejected_count: usize,
    /// What a side-view camera (looking along y) can count: the blobs of the particles'
    /// projection that the same rule calls ejected at the end of the run (`sim::ejection`, "the
    /// rule in projection").
    /// 2D runs lie in the x–z plane, so theirs is the rule on the run itself, by blobs.
    #[serde(default)]
    pub ejected_blobs_side: usize,
    /// The same for a camera looking up through the wall (along z); null for 2D runs.
    #[serde(default)]
    pub ejected_blobs_bottom: Option<usize>,
    /// At least one particle ejected.
    pub splashed: bool,
    /// When the first ejected particle last left the drop (s), null without a splash.
    pub first_ejection_time_s: Option<f64>,
    /// Where the ejected particles come from, counted (`sim::escapes`; the run folder's
    /// `escapes.csv` has them one by one).
    #[serde(default)]
    pub escapes: crate::sim::escapes::EscapeTally,
    /// Not splashed and the centre of mass rose with (v/U₀)² ≥ observe::BOUNCE_RATIO.
    pub bounced: bool,
    /// Which ejection rule counted.
    pub ejection_rule: String,
    /// U₀ (m/s).
    pub impact_speed_m_s: f64,
    /// t₀ = r_p/U₀ (s).
    pub t0_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// St (null when μ = 0).
    pub stokes: Option<f64>,
    /// St_w (null when β μ = 0).
    pub wall_stokes: Option<f64>,
    /// We_p (null when σ = 0).
    pub particle_weber: Option<f64>,
    /// How the drop was packed.
    pub packing: PackingReport,
    /// Energies.
    pub energy: EnergyBudget,
    /// Neighbour-list builds.
    pub neighbour_builds: u64,
    /// Implicit solver statistics.
    pub solver: SolverStats,
    /// Where the time went.
    pub timing: Timing,
    /// Threads used.
    pub threads: usize,
    /// Seed.
    pub seed: u64,
}

pub(super) fn ok_status() -> String {
    "ok".into()
}

/// The warnings a run's solver statistics call for.
pub fn solver_warnings(s: &SolverStats, tolerance: f64, max_iterations: usize) -> Vec<String> {
    let mut w = Vec::new();
    if s.unconverged > 0 {
        w.push(format!(
            "{} of {} drag solves stopped at numerics.solver_max_iterations = {max_iterations} before \
             reaching numerics.solver_tolerance = {tolerance:e}: their velocities carry the residual left \
             (raise numerics.solver_max_iterations, or numerics.steps_per_contact for a shorter step \
             and a lighter drag load)",
            s.unconverged, s.solves
        ));
    }
    w
}

pub(super) fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The LAMMPS-style end-of-run block: loop time, steps, particle-steps/s and the share of each stage.
pub fn end_of_run_block(s: &Summary) -> String {
    use std::fmt::Write;
    let t = &s.timing;
    let total = t.total_s().max(1e-12);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Loop time of {:.4} on {} threads for {} steps with {} particles",
        s.wall_time_s, s.threads, s.steps, s.particles
    );
    let _ = writeln!(
        o,
        "Performance: {:.4e} particle-steps/s, {:.1} steps/s, dt = {:.4e} s ({})",
        s.particle_steps_per_s,
        s.steps as f64 / s.wall_time_s.max(1e-12),
        s.dt_s,
        s.limiting_effect
    );
    let _ = writeln!(
        o,
        "Setup time of {:.4}: packing ({} sweeps), the first neighbour list and forces",
        s.setup_wall_time_s, s.packing.sweeps
    );
    let _ = writeln!(o, "Section     |  time (s)  | %total");
    let _ = writeln!(o, "------------+------------+-------");
    for (name, v) in [
        ("Forces", t.forces_s),
        ("Lubrication", t.lubrication_s),
        ("Neighbours", t.neighbours_s),
        ("Integration", t.integration_s),
        ("Output", t.output_s),
    ] {
        let _ = writeln!(o, "{name:<11} | {v:>10.4} | {:>5.1}", 100.0 * v / total);
    }
    let _ = writeln!(o, "Neighbour list builds = {}", s.neighbour_builds);
    if s.solver.explicit_steps > 0 {
        let _ = writeln!(
            o,
            "Explicit lubrication: {} steps, {} of them corrected for coupling (drag load dt·λ at most {:.3})",
            s.solver.explicit_steps, s.solver.corrected_steps, s.solver.largest_drag_load
        );
    }
    if s.solver.solves > 0 {
        let _ = writeln!(
            o,
            "Implicit lubrication: {} solves, {:.2} iterations each on average, at most {}, {} unconverged",
            s.solver.solves,
            s.solver.iterations as f64 / s.solver.solves as f64,
            s.solver.max_iterations,
            s.solver.unconverged
        );
    }
    let _ = writeln!(
        o,
        "Energy balance: largest error {:.3e} of the initial energy; effects on: {}",
        s.energy.max_balance_error_ratio,
        s.effects.join(", ")
    );
    o
}
