//! What a run measures: the timeseries rows and the bounce threshold. Whether particles were
//! ejected (a splash) is decided by the rule shared with the video analysis, `sim::ejection`,
//! which the run observes at every timeseries row.

use serde::{Deserialize, Serialize};

/// The restored-energy ratio above which a drop that did not splash counts as bounced:
/// (largest upward centre-of-mass speed / U₀)² ≥ 1e-3, an upward speed of 3 % of U₀. The paper
/// counts "any upward motion after the impact"; below the threshold a 2D drop at most drifts up
/// (up to 9e-4, most often under 1e-4 or not at all), while the 2D bounces restore from 1e-3 up
/// to about 0.9 on the smallest discs (the map over St, D/d and seeds: `reports/bounce-2d`).
pub const BOUNCE_RATIO: f64 = 1e-3;

/// One timeseries row (the CSV columns, units in the names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Simulated time (s).
    pub time_s: f64,
    /// Height of the centre of mass (m).
    pub com_z_m: f64,
    /// Vertical velocity of the centre of mass (m/s).
    pub com_vz_m_s: f64,
    /// Kinetic energy (J).
    pub kinetic_energy_j: f64,
    /// Hertz energy of the overlaps (J).
    pub elastic_energy_j: f64,
    /// Energy stored by plug-in effects such as capillary bridges (J).
    pub hook_energy_j: f64,
    /// Energy dissipated so far (J).
    pub dissipated_energy_j: f64,
    /// Work done by gravity so far (J).
    pub gravity_work_j: f64,
    /// kinetic + elastic + hook + dissipated − gravity work: constant up to integration error (J).
    pub energy_balance_j: f64,
    /// Angular momentum about the centre of mass (kg·m²/s).
    pub angular_momentum_x_kg_m2_s: f64,
    /// y component (the in-plane rotation of a 2D drop).
    pub angular_momentum_y_kg_m2_s: f64,
    /// z component.
    pub angular_momentum_z_kg_m2_s: f64,
    /// Particle–particle contacts.
    pub contact_count: usize,
    /// Particle–wall contacts.
    pub wall_contact_count: usize,
    /// Largest overlap over radius.
    pub max_overlap_over_radius: f64,
    /// Particles flagged as surface at the last re-flag (0 without capillary bridges).
    pub surface_particle_count: usize,
    /// Capillary bridges now (0 without them).
    pub bridge_count: usize,
    /// Surface energy the bridges hold, Σ W(s) (J); the capillary potential in
    /// `hook_energy_j` is minus this.
    pub capillary_energy_j: f64,
}
