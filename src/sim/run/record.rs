//! What a run records at every output interval: the timeseries row (energies, centre of mass,
//! angular momentum, contacts, the hooks' columns) and the energy balance.

use crate::error::{Error, Result};
use crate::fsutil::write_atomic;
use crate::sim::integrate::Simulation;
use crate::sim::observe::Row;
use std::path::Path;

/// Records a run's timeseries rows: the energy balance counts the work gravity did since t = 0.
pub(super) struct Recorder {
    /// The drop's mass (kg).
    pub total_mass_kg: f64,
    /// g (m/s²), 0 with gravity off.
    pub g_m_s2: f64,
    /// The centre of mass's height at t = 0 (m).
    pub com_z0_m: f64,
}

impl Recorder {
    /// The row of `sim` now, pushed onto `rows`; returns the energy balance (kinetic + elastic
    /// + stored + dissipated − gravity's work) and gravity's work (J).
    pub fn record(&self, sim: &Simulation, rows: &mut Vec<Row>) -> (f64, f64) {
        let o = sim.observe();
        let p = &sim.particles;
        let com = p.centre_of_mass_m();
        let vc = p.centre_of_mass_velocity_m_s();
        let l = p.angular_momentum_kg_m2_s();
        let gravity_work = self.total_mass_kg * self.g_m_s2 * (self.com_z0_m - com.z);
        let cols = sim.hook_columns();
        let col = |name: &str| cols.iter().find(|(n, _)| n == name).map_or(0.0, |c| c.1);
        let balance = o.kinetic_j + o.elastic_j + o.hook_j + sim.dissipated_j() - gravity_work;
        rows.push(Row {
            time_s: sim.time_s,
            com_z_m: com.z,
            com_vz_m_s: vc.z,
            kinetic_energy_j: o.kinetic_j,
            elastic_energy_j: o.elastic_j,
            hook_energy_j: o.hook_j,
            dissipated_energy_j: sim.dissipated_j(),
            gravity_work_j: gravity_work,
            energy_balance_j: balance,
            angular_momentum_x_kg_m2_s: l.x,
            angular_momentum_y_kg_m2_s: l.y,
            angular_momentum_z_kg_m2_s: l.z,
            contact_count: o.contacts,
            wall_contact_count: o.wall_contacts,
            max_overlap_over_radius: o.max_overlap_over_radius,
            surface_particle_count: col("surface_particle_count") as usize,
            bridge_count: col("bridge_count") as usize,
            capillary_energy_j: col("capillary_energy_j"),
        });
        (balance, gravity_work)
    }
}

/// Write the timeseries as CSV (columns as [`Row`]'s fields, units in the names).
pub fn write_timeseries(path: &Path, rows: &[Row]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| Error::Failed(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| Error::Failed(e.to_string()))?;
    write_atomic(path, &bytes)
}
