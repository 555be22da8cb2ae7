//! Energies, contact counts and the largest overlap at one instant.

use super::sums::MIN_LEN;
use super::Simulation;
use crate::sim::effects::hertz;
use crate::sim::team;

/// Energies and counts at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Observables {
    /// Kinetic energy (J).
    pub kinetic_j: f64,
    /// Elastic (Hertz) energy, particles and wall (J).
    pub elastic_j: f64,
    /// Energy stored by hooks (J).
    pub hook_j: f64,
    /// Particle–particle contacts.
    pub contacts: usize,
    /// Particle–wall contacts.
    pub wall_contacts: usize,
    /// Largest overlap over the particle's radius.
    pub max_overlap_over_radius: f64,
}

impl Simulation {
    /// Energies, contact counts and the largest overlap now.
    pub fn observe(&self) -> Observables {
        let p = &self.particles;
        let (x, rad) = (&p.position_m, &p.radius_m);
        let e = self.model.youngs_modulus_pa;
        let nl = &self.neighbours;
        let full = nl.full_rows();
        let per_particle = |i: usize| {
            let mut el = 0.0;
            let mut contacts = 0;
            let mut worst = 0.0_f64;
            for &j in full.row(i) {
                let j = j as usize;
                let lim = rad[i] + rad[j];
                let dist = (x[i] - x[j]).norm();
                if dist < lim {
                    let ov = lim - dist;
                    el += 0.5 * hertz::energy(hertz::stiffness(e, rad[i] * rad[j] / lim), ov);
                    if j > i {
                        contacts += 1;
                    }
                    worst = worst.max(ov / rad[i]);
                }
            }
            let gap = x[i].z - rad[i];
            let wall = if gap < 0.0 {
                el += hertz::energy(hertz::stiffness(e, rad[i]), -gap);
                worst = worst.max(-gap / rad[i]);
                1
            } else {
                0
            };
            (el, contacts, wall, worst)
        };
        let per: Vec<(f64, usize, usize, f64)> = if self.parallel() {
            let chunk = |c: usize| {
                (c * MIN_LEN..((c + 1) * MIN_LEN).min(p.len())).map(per_particle).collect::<Vec<_>>()
            };
            team::map(p.len().div_ceil(MIN_LEN), chunk).concat()
        } else {
            (0..p.len()).map(per_particle).collect()
        };
        let mut o = Observables { kinetic_j: p.kinetic_energy_j(), ..Default::default() };
        for (el, c, w, worst) in per {
            o.elastic_j += el;
            o.contacts += c;
            o.wall_contacts += w;
            o.max_overlap_over_radius = o.max_overlap_over_radius.max(worst);
        }
        o.hook_j = self.hooks.iter().map(|h| h.energy_j(p, nl)).sum();
        o
    }
}
