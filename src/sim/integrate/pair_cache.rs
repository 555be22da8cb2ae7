//! The constants of every pair of the neighbour list that depend only on the radii and masses
//! (the contact stiffness, the dashpot prefactor, the lubrication law), cached at each rebuild of
//! the list, and the wall's per particle.

use super::{Simulation, V3};
use crate::sim::effects::{dry_restitution, hertz, lubrication};

/// The constants of one pair that the force pass reads, packed in one record so that the pass
/// streams a single array.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ContactConst {
    /// The partner j > i (a copy of `half_index[k]`, k the pair's number).
    pub(super) j: u32,
    /// r_i + r_j.
    pub(super) sum_radius_m: f64,
    /// Hertz stiffness K.
    pub(super) stiffness: f64,
    /// The dashpot prefactor γ √(m* K) (0 when the dry limit is off).
    pub(super) dashpot: f64,
}

/// Per-pair constants for the current neighbour list (indexed like `half_index`).
#[derive(Default)]
pub(super) struct PairCache {
    /// The list build these belong to (0: none yet).
    pub(super) build: u64,
    /// The contact constants of the pairs that can touch before the next rebuild, in list
    /// order, rows at `contact_start[i]..contact_start[i + 1]`: those whose gap at the build was
    /// below the skin (every particle moves less than skin/2 before the list is rebuilt, so a
    /// gap closes by less than the skin). With lubrication on, the list reaches further and
    /// most of its pairs cannot touch; the force pass skips them.
    pub(super) contact: Vec<ContactConst>,
    pub(super) contact_start: Vec<u32>,
    /// The lubrication constants of each pair (empty when lubrication is off), and the explicit
    /// pass's other constants.
    pub(super) lubrication: Vec<LubConst>,
    pub(super) explicit: Vec<ExplicitConst>,
}

/// Per-particle constants of the wall contact (the radii and masses are fixed).
pub(super) struct WallConst {
    /// Hertz stiffness K of particle i on the wall.
    pub(super) stiffness: Vec<f64>,
    /// The wall dashpot's prefactor γ √(m_i K) (empty when the dry limit is off).
    pub(super) dashpot: Vec<f64>,
}

/// The lubrication constants of one pair of the list.
#[derive(Debug, Clone, Copy)]
pub(super) struct LubConst {
    pub(super) law: lubrication::Law,
    /// r_i + r_j.
    pub(super) sum_radius_m: f64,
    /// (r_i + r_j + the cut-off gap)²: beyond this squared distance the pair has no drag, found
    /// without a square root (most pairs of the list are).
    pub(super) reach2_m2: f64,
}

/// What the explicit pass reads of a pair besides its `LubConst` (apart, so that the solve's
/// pair pass streams only what it reads).
#[derive(Debug, Clone, Copy)]
pub(super) struct ExplicitConst {
    /// Hertz stiffness K.
    pub(super) stiffness: f64,
    /// The dry-limit dashpot prefactor γ √(m* K) (0 when the dry limit is off).
    pub(super) dashpot: f64,
    /// dt/m*: the step over the pair's reduced mass.
    pub(super) step_over_reduced_mass: f64,
}

/// A lubricated pair this step (c > 0), for the serial passes. Its dashpot c n nᵀ is stored as
/// w d dᵀ (w = c/|d|²), which needs no unit vector. The drag's two stages (`drag_stages.rs`)
/// solve with the same matrix, so one weight serves both.
#[derive(Debug, Clone, Copy)]
pub(super) struct LubPair {
    /// The partner j > i.
    pub(super) j: u32,
    /// w = c/|d|² (with the stages, `drag_stages.rs`, both stages' γc/|d|²).
    pub(super) w: f64,
    /// x_i − x_j at mid-step.
    pub(super) d: V3,
}

/// The lubrication reach, in units of the cut-off gap, beyond the contact distance.
const REACH_OVER_CUTOFF: f64 = 1.1;

impl Simulation {
    /// The per-pair constants of the list just built.
    pub(super) fn cache_pairs(&mut self) {
        let Simulation { model, particles, neighbours: nl, pairs, .. } = self;
        let (x, rad, mass) = (&particles.position_m, &particles.radius_m, &particles.mass_kg);
        let e = model.youngs_modulus_pa;
        // A margin over the skin for round-off in the distances.
        let reach = 1.01 * nl.skin_m;
        pairs.contact.clear();
        pairs.contact_start.clear();
        pairs.contact_start.push(0);
        let lm = model.lubrication.as_ref();
        pairs.lubrication.clear();
        pairs.explicit.clear();
        for i in 0..particles.len() {
            for k in nl.half_start[i] as usize..nl.half_start[i + 1] as usize {
                let j = nl.half_index[k] as usize;
                let lim = rad[i] + rad[j];
                let r_eff = rad[i] * rad[j] / lim;
                let stiffness = hertz::stiffness(e, r_eff);
                let dashpot = match model.dry_damping {
                    Some(gm) => {
                        let m_star = mass[i] * mass[j] / (mass[i] + mass[j]);
                        dry_restitution::dashpot_prefactor(gm, m_star, stiffness)
                    }
                    None => 0.0,
                };
                if (x[i] - x[j]).norm_squared() < (lim + reach) * (lim + reach) {
                    pairs.contact.push(ContactConst { j: j as u32, sum_radius_m: lim, stiffness, dashpot });
                }
                if let Some(l) = lm {
                    let law = lubrication::Law::pair(
                        l.geometry,
                        l.viscosity_pa_s,
                        r_eff,
                        l.roughness_ratio,
                        l.numerics.lubrication_cutoff_over_radius,
                    );
                    // A step that crosses the cut-off has its drag from the crossing on
                    // (`Law::step_coefficient`), so a pair just outside it at the step's start
                    // must be found too: a margin of a tenth of the cut-off gap, far more than
                    // a step's relative motion (a small part of the Hertz overlap).
                    let reach = lim + REACH_OVER_CUTOFF * law.cutoff_gap_m();
                    pairs.lubrication.push(LubConst { law, sum_radius_m: lim, reach2_m2: reach * reach });
                    pairs.explicit.push(ExplicitConst {
                        stiffness,
                        dashpot,
                        step_over_reduced_mass: model.dt_s * (mass[i] + mass[j]) / (mass[i] * mass[j]),
                    });
                }
            }
            pairs.contact_start.push(pairs.contact.len() as u32);
        }
        pairs.build = nl.builds;
    }
}
