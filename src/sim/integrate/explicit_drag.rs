//! The explicit lubrication pass: contacts and the lubricated pairs in one walk over the
//! neighbour list (the pairs within reach found once for both), and the wall beside its contact.
//!
//! Backward Euler makes the drag stable at any stiffness, but a solve costs a pass over the
//! lubricated pairs per iteration on top of the pass that finds them. Where the drag is soft
//! enough for the contacts' time step it needs neither. How soft is measured each pass by the
//! drag's load, the Gershgorin bound of dt·λ_max for the drag rate matrix M⁻¹C,
//! L = max_i dt (2 Σ_j c_ij + c_wall,i) / m_i: an explicit update damps every relative mode by
//! (1 − dt λ) per step, which is stable below 2 and never reverses a velocity below 1. The
//! step uses each pair's own backward Euler while L stays within
//! `numerics.explicit_drag_limit`, the corrected scheme (`corrected_drag.rs`) up to
//! `numerics.corrected_drag_limit`, and is implicit otherwise (`solve.rs`).
//!
//! **After the kick** (`Numerics::drag_after_kick`, the default). The pass computes each
//! lubricated pair's drag D for the next step (`drag`): what backward Euler would give the pair
//! alone over the step, c/(1 + dt c/m*) along the line of centres at mid-step, at the velocities
//! the step will have after its first half kick. Those are v + dt F/m with the forces this very
//! pass computes; it takes the last pass's F instead, an error of dt ΔF/m in the velocity the
//! drag sees (second order), none for a pair pressed at a steady force. The step, after the
//! kick, takes v₁ = v + dt D/m: the per-pair scheme stops there; the corrected scheme keeps each
//! lubricated pair's weight w = c/|d|² and line of centres from the pass, and takes two
//! fixed-point steps of the coupled backward Euler v′ = v − dt M⁻¹C v′ from v₁
//! (`Simulation::apply_explicit_drag_after_kick`). For a pair alone v₁ is that backward Euler
//! already and the fixed-point steps leave it: a pressed pair creeps at F/c, the approach law is
//! the solve's at any dt c/m* (`tests/sim_closed_forms.rs`). Where pairs couple, each
//! fixed-point step multiplies the predictor's error by −dt M⁻¹C, whose spectral radius the load
//! (of the plain coefficients, for this scheme) bounds: below 1 it contracts; up to 2 the steps'
//! explicit part alone would still be stable (|1 − dt λ| ≤ 1). Beyond 1 this is measured, not
//! proven (the property tests draw loads to 2). The schemes' accuracy and cost against a solved
//! reference are in `docs/numerics.md`.
//!
//! **Before the kick** (`drag_after_kick = false`): the pass computes each pair's drag D for the
//! next step (`drag`), the step applies it as a velocity change before the kick, its dissipation
//! booked exactly, and the corrected scheme takes v + dt D/m as the predictor and one fixed-point
//! step from it. The drift then moves with a velocity the drag has not seen: a pressed pair
//! creeps (1 + L) times too fast under each pair's drag, which saw neither half kick
//! (`tests/sim_closed_forms.rs`).

use super::corrected_drag::corrected_drag;
use super::drag_stages::{split, Split};
use super::pair_cache::{ExplicitConst, LubConst, LubPair, WallConst};
use super::row_blocks::blocks_of;
use super::sums::each;
use super::{team, Simulation, V3};
use crate::sim::effects::gravity::wall_and_weight;
use crate::sim::effects::hertz::touching_force;
use crate::sim::effects::lubrication::Law;
use crate::sim::neighbours::NeighbourList;
use std::ops::Range;

/// One pair's drag D on i for the next step and its coefficient c. `d` = x_i − x_j inside the
/// pair's reach, `dv` = v_i − v_j, `half_dt` = dt/2.
///
/// D is what backward Euler would give the pair alone over the step, at the positions the solve
/// uses, x + (dt/2) v: c/(1 + dt c/m*) there, along the line of centres there. Applied before the
/// kick as the solve's velocity change is, its impulse is then the midpoint rule of ∫ c ds over
/// the drift, and the two schemes agree wherever the pairs do not couple strongly (the load is
/// small). Like the solve's, as w d dᵀ: one square root and one division.
#[inline(always)]
fn drag(d: V3, dv: V3, l: &LubConst, e: &ExplicitConst, half_dt: f64) -> (V3, f64) {
    let dm = d + dv * half_dt;
    let dist2m = dm.norm_squared();
    if dist2m > 0.0 {
        let gap = dist2m.sqrt() - l.sum_radius_m;
        let w = l.law.weight_over_step(gap, dist2m, e.step_over_reduced_mass);
        (dm * (-w * dm.dot(&dv)), w * dist2m)
    } else {
        // Coincident centres have no line of centres: no drag, and an infinite load sends the
        // step to the solve, which handles them.
        (V3::zeros(), f64::INFINITY)
    }
}

/// One pair's drag on i by the stages (`drag_stages.rs`), the pair taken alone: the part D_A
/// before the drift (u_a → u_b) and D_B after it (u_b → the step's end), both on the kicked
/// velocities u_a, and the
/// load c/(1 + dt c/m*) of the whole step's coefficient (the cut-off crossing located inside the
/// step). `dt` = 2 `half_dt`.
#[inline(always)]
fn split_drag(d: V3, dv: V3, l: &LubConst, e: &ExplicitConst, half_dt: f64) -> PairDrag {
    let dm = d + dv * half_dt;
    let dist2m = dm.norm_squared();
    if dist2m > 0.0 {
        let dist = dist2m.sqrt();
        let along = dm.dot(&dv);
        let tau = e.step_over_reduced_mass;
        let s = split(&l.law, dist - l.sum_radius_m, 2.0 * half_dt * along / dist, tau);
        let per_d = along / dist2m;
        (dm * (-s.alone_before * per_d), dm * (-s.alone_after * per_d), s.c / (1.0 + s.c * tau))
    } else {
        (V3::zeros(), V3::zeros(), f64::INFINITY)
    }
}

/// A pair's drag on i before and after the drift, and its load.
pub(super) type PairDrag = (V3, V3, f64);

/// A pair within reach: (pair number, x_i − x_j, its squared length).
type Near = (u32, V3, f64);

/// One block of rows of the explicit pass or of the solve (all rows when serial, `row_blocks.rs`
/// when threaded): its scratch, and the lubricated pairs it keeps for the corrected scheme's
/// fixed-point steps or for the solve's product (`solve_blocks.rs`).
#[derive(Debug, Default)]
pub(super) struct ExplicitBlock {
    /// The rows.
    pub rows: Range<usize>,
    /// One row's pairs within reach (also the solve's, `solve_blocks.rs`), the touching ones
    /// among them (indices into `near`), and their drags.
    pub near: Vec<Near>,
    touching: Vec<u32>,
    drags: Vec<PairDrag>,
    /// The lubricated pairs of each row in order, rows at `active_start[i - rows.start]..`.
    pub active: Vec<LubPair>,
    pub active_start: Vec<u32>,
    /// The kept pairs whose partner lies beyond the block: (row, index into `active`), in order.
    pub crossing: Vec<(u32, u32)>,
}

impl ExplicitBlock {
    /// `blocks` made one per range of rows, each keeping its buffers.
    pub fn set_rows(blocks: &mut Vec<ExplicitBlock>, ranges: &[Range<usize>]) {
        blocks.resize_with(ranges.len(), ExplicitBlock::default);
        blocks.iter_mut().zip(ranges).for_each(|(b, r)| b.rows = r.clone());
    }
}

/// A block's per-particle outputs, indexed from its first row: the forces, the dashpot's
/// share (empty without the dry limit), the drag before the drift and after it (the latter
/// zero without the stages), the coefficient sum then load, and the wall's plain drag
/// coefficient (the corrected scheme's; both stages', with them).
pub(super) struct BlockOut<'a> {
    force: &'a mut [V3],
    damping: &'a mut [V3],
    drag: &'a mut [V3],
    drag_after: &'a mut [V3],
    load: &'a mut [f64],
    wall_c: &'a mut [f64],
}

/// What the explicit pass reads: the particles, the list and its pair constants, the wall.
struct Inputs<'a> {
    x: &'a [V3],
    v: &'a [V3],
    /// The velocities the drag acts on (after the kick: `v` plus the kick the last forces
    /// predict).
    vd: &'a [V3],
    nl: &'a NeighbourList,
    laws: &'a [LubConst],
    extra: &'a [ExplicitConst],
    half_dt: f64,
    /// The drag by the stages (after the kick, `drag_stages.rs`), else the whole step's before it.
    split: bool,
    wall: WallPass<'a>,
}

impl Inputs<'_> {
    /// Pair k = (i, j)'s drag and coefficient (zero beyond reach: `None`), and its contact
    /// force and dashpot share if it touches.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn crossing_pair<const DAMPED: bool, const CORRECTED: bool>(
        &self,
        i: usize,
        k: usize,
    ) -> Option<(PairDrag, Option<(V3, V3)>)> {
        let j = self.nl.half_index[k] as usize;
        let d = self.x[i] - self.x[j];
        let dist2 = d.norm_squared();
        let (l, e) = (&self.laws[k], &self.extra[k]);
        if dist2 >= l.reach2_m2 {
            return None;
        }
        let dv = self.vd[i] - self.vd[j];
        let g = if CORRECTED {
            corrected_drag(d, dv, l, e, self.half_dt, self.split).0
        } else if self.split {
            split_drag(d, dv, l, e, self.half_dt)
        } else {
            let (g, c) = drag(d, dv, l, e, self.half_dt);
            (g, V3::zeros(), c)
        };
        let touch = (dist2 < l.sum_radius_m * l.sum_radius_m).then(|| {
            touching_force::<DAMPED>(d, dist2, self.v[i] - self.v[j], l.sum_radius_m, e.stiffness, e.dashpot)
        });
        Some((g, touch))
    }

    /// One block: its outputs zeroed, the pairs that cross into it from earlier blocks
    /// (`crossing`, in row order), its rows ([`rows`]), then each of its particles' wall and
    /// gravity. Returns the block's largest load.
    fn block<const DAMPED: bool, const CORRECTED: bool, const BLOCKED: bool>(
        &self,
        crossing: &[(u32, u32)],
        scratch: &mut ExplicitBlock,
        out: BlockOut,
    ) -> f64 {
        let BlockOut { force, damping, drag: drag_out, drag_after, load, wall_c } = out;
        // Serially (one block from row 0) the offsets vanish at compile time.
        let lo = if BLOCKED { scratch.rows.start } else { 0 };
        force.iter_mut().for_each(|f| *f = V3::zeros());
        damping.iter_mut().for_each(|f| *f = V3::zeros());
        drag_out.iter_mut().for_each(|f| *f = V3::zeros());
        drag_after.iter_mut().for_each(|f| *f = V3::zeros());
        load.iter_mut().for_each(|c| *c = 0.0);
        // The partners' side of the incoming pairs, in the serial pass's order per array.
        for &(i, k) in crossing {
            let j = self.nl.half_index[k as usize] as usize - lo;
            if let Some(((g, ga, c), touch)) = self.crossing_pair::<DAMPED, CORRECTED>(i as usize, k as usize)
            {
                drag_out[j] -= g;
                drag_after[j] -= ga;
                load[j] += c;
                if let Some((f, fd)) = touch {
                    force[j] -= f;
                    if DAMPED {
                        damping[j] -= fd;
                    }
                }
            }
        }
        rows::<DAMPED, CORRECTED, BLOCKED>(self, scratch, force, damping, drag_out, drag_after, load);
        let w = &self.wall;
        let mut largest = 0.0_f64;
        // Zipped, not indexed: no bounds checks in a loop over every particle.
        let outs = force
            .iter_mut()
            .zip(drag_out.iter_mut())
            .zip(drag_after.iter_mut())
            .zip(load.iter_mut())
            .zip(wall_c.iter_mut());
        for (i, ((((f, g), ga), c), wc)) in scratch.rows.clone().zip(outs) {
            if self.split {
                let s = w.split(i);
                if CORRECTED {
                    *wc = s.stage;
                }
                w.add_split(i, &s, CORRECTED, f, g, ga, c);
            } else {
                let c_plain = if CORRECTED { w.wall_coefficient(i) } else { 0.0 };
                if CORRECTED {
                    *wc = c_plain;
                }
                w.add(i, c_plain, f, g, c);
            }
            // A maximum is exact in any order.
            largest = largest.max(*c);
        }
        if DAMPED {
            for (i, fd) in scratch.rows.clone().zip(damping.iter_mut()) {
                fd.z += w.wall_and_weight(i).1;
            }
        }
        largest
    }
}

/// The rows of one block: each lubricated pair once, added to i and subtracted from j (c
/// added to both) as it goes, into outputs indexed from the block's first row; a partner
/// beyond the block is left to its own block (`row_blocks.rs`). A row's pairs within reach,
/// and among them the touching ones, are found first without a branch, then the drags, then
/// the contacts: which pairs touch is unpredictable, and a mispredicted branch among them would
/// serialise the square roots and divisions.
/// The drags are taken at the velocities `vd` (the contacts' dashpot at `v`).
/// With `CORRECTED`, the drag is [`corrected_drag`]'s and the lubricated pairs are packed into
/// `active` by rows (`active_start`) for the fixed-point steps.
#[inline(always)]
fn rows<const DAMPED: bool, const CORRECTED: bool, const BLOCKED: bool>(
    input: &Inputs,
    scratch: &mut ExplicitBlock,
    force: &mut [V3],
    damping: &mut [V3],
    drag_out: &mut [V3],
    drag_after: &mut [V3],
    coefficient_sum: &mut [f64],
) {
    let Inputs { x, v, vd, nl, laws, extra, half_dt, split: split_on, .. } = *input;
    let ExplicitBlock { rows, near, touching, drags, active, active_start, crossing } = scratch;
    let (lo, hi) = (if BLOCKED { rows.start } else { 0 }, rows.end);
    if CORRECTED {
        active.clear();
        active_start.clear();
        active_start.push(0);
        crossing.clear();
    }
    for i in rows.clone() {
        let (xi, vi, vdi) = (x[i], v[i], vd[i]);
        let row = nl.half_start[i] as usize..nl.half_start[i + 1] as usize;
        // Grown only, each on its own.
        if near.len() < row.len() {
            near.resize(row.len(), (0, V3::zeros(), 0.0));
        }
        if touching.len() < row.len() {
            touching.resize(row.len(), 0);
        }
        let (mut found, mut touch) = (0, 0);
        for k in row {
            let d = xi - x[nl.half_index[k] as usize];
            let dist2 = d.norm_squared();
            let l = &laws[k];
            near[found] = (k as u32, d, dist2);
            touching[touch] = found as u32;
            let within = dist2 < l.reach2_m2;
            touch += (within & (dist2 < l.sum_radius_m * l.sum_radius_m)) as usize;
            found += within as usize;
        }
        // The drags first into the row's buffer, then added up: a loop with no stores to the
        // particles' arrays lets the square roots and divisions of successive pairs overlap.
        if drags.len() < found {
            drags.resize(found, (V3::zeros(), V3::zeros(), 0.0));
        }
        for (&(k, d, _), out) in near[..found].iter().zip(drags.iter_mut()) {
            let j = nl.half_index[k as usize] as usize;
            if CORRECTED {
                let (g, w, dm) =
                    corrected_drag(d, vdi - vd[j], &laws[k as usize], &extra[k as usize], half_dt, split_on);
                *out = g;
                if w > 0.0 {
                    if BLOCKED && j >= hi {
                        crossing.push((i as u32, active.len() as u32));
                    }
                    active.push(LubPair { j: j as u32, w, d: dm });
                }
            } else if split_on {
                *out = split_drag(d, vdi - vd[j], &laws[k as usize], &extra[k as usize], half_dt);
            } else {
                let (g, c) = drag(d, vdi - vd[j], &laws[k as usize], &extra[k as usize], half_dt);
                *out = (g, V3::zeros(), c);
            }
        }
        if CORRECTED {
            active_start.push(active.len() as u32);
        }
        let (mut gi, mut gai, mut ci) = (drag_out[i - lo], drag_after[i - lo], coefficient_sum[i - lo]);
        for (&(k, _, _), &(g, ga, c)) in near[..found].iter().zip(drags.iter()) {
            let j = nl.half_index[k as usize] as usize - lo;
            gi += g;
            gai += ga;
            ci += c;
            if !BLOCKED || j < hi - lo {
                drag_out[j] -= g;
                drag_after[j] -= ga;
                coefficient_sum[j] += c;
            }
        }
        drag_out[i - lo] = gi;
        drag_after[i - lo] = gai;
        coefficient_sum[i - lo] = ci;
        let (mut fi, mut di) = (force[i - lo], if DAMPED { damping[i - lo] } else { V3::zeros() });
        for &m in &touching[..touch] {
            let (k, d, dist2) = near[m as usize];
            let j = nl.half_index[k as usize] as usize;
            let (l, e) = (&laws[k as usize], &extra[k as usize]);
            let (f, fd) =
                touching_force::<DAMPED>(d, dist2, vi - v[j], l.sum_radius_m, e.stiffness, e.dashpot);
            fi += f;
            if let Some(fj) = force.get_mut(j - lo) {
                *fj -= f;
            }
            if DAMPED {
                di += fd;
                if let Some(dj) = damping.get_mut(j - lo) {
                    *dj -= fd;
                }
            }
        }
        force[i - lo] = fi;
        if DAMPED {
            damping[i - lo] = di;
        }
    }
}

/// What the explicit pass adds per particle after the pairs: the wall's contact and drag, and
/// gravity (the `Simulation`'s fields it reads).
struct WallPass<'a> {
    x: &'a [V3],
    v: &'a [V3],
    /// The velocities the drag acts on (see `serial`).
    vd: &'a [V3],
    rad: &'a [f64],
    mass: &'a [f64],
    inverse_mass: &'a [f64],
    wall: &'a WallConst,
    wall_law: &'a [Law],
    damped: bool,
    corrected: bool,
    g: Option<f64>,
    dt: f64,
    half_dt: f64,
}

impl WallPass<'_> {
    /// Particle i's gap to the wall at mid-step, where the drag is taken.
    #[inline(always)]
    fn half_step_gap(&self, i: usize) -> f64 {
        self.x[i].z - self.rad[i] + self.half_dt * self.vd[i].z
    }

    /// The wall's plain drag coefficient on particle i at mid-step.
    #[inline(always)]
    fn wall_coefficient(&self, i: usize) -> f64 {
        self.wall_law[i].coefficient(self.half_step_gap(i))
    }

    /// The wall's drag on particle i over the step by the stages (`drag_stages.rs`).
    #[inline(always)]
    fn split(&self, i: usize) -> Split {
        let tau = self.dt * self.inverse_mass[i];
        split(&self.wall_law[i], self.half_step_gap(i), self.dt * self.vd[i].z, tau)
    }

    /// [`Self::add`] with the stages: the before-drift drag to `fg`, the after-drift one to
    /// `fga` (the corrected scheme's predictors of the two stages); the load from the step's coefficient (c/(1 + dt c/m) for each pair's scheme, c for
    /// the corrected one's, as unsplit).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add_split(
        &self,
        i: usize,
        s: &Split,
        corrected: bool,
        f: &mut V3,
        fg: &mut V3,
        fga: &mut V3,
        load: &mut f64,
    ) {
        let fz = self.wall_and_weight(i).0;
        let tau = self.dt * self.inverse_mass[i];
        let vz = self.vd[i].z;
        f.z += fz;
        // The corrected scheme predicts the solve's stages instead.
        if corrected {
            fg.z -= s.alone_stage * vz;
            fga.z -= s.alone_stage2 * vz;
        } else {
            fg.z -= s.alone_before * vz;
            fga.z -= s.alone_after * vz;
        }
        *load = tau * (2.0 * *load + if corrected { s.c } else { s.c / (1.0 + s.c * tau) });
    }

    /// The wall's normal force on particle i plus its weight, and the wall dashpot's share.
    #[inline(always)]
    fn wall_and_weight(&self, i: usize) -> (f64, f64) {
        let eta = if self.damped { Some(self.wall.dashpot[i]) } else { None };
        let (k, r, x, v) = (self.wall.stiffness[i], self.rad[i], self.x[i].z, self.v[i].z);
        wall_and_weight(k, eta, r, x, v, self.mass[i], self.g)
    }

    /// The wall's contact and gravity added to particle i's force `f`, the wall's drag to its
    /// drag `fg`, and its load from its pairs' coefficient sum `load` (module doc), with the
    /// wall's plain coefficient `c_plain` for the corrected scheme.
    #[inline(always)]
    fn add(&self, i: usize, c_plain: f64, f: &mut V3, fg: &mut V3, load: &mut f64) {
        let fz = self.wall_and_weight(i).0;
        let tau = self.dt * self.inverse_mass[i];
        let cw = self.wall_law[i].coefficient_over_step(self.half_step_gap(i), tau);
        let drag_z = -cw * self.vd[i].z;
        f.z += fz;
        fg.z += drag_z;
        *load = tau * (2.0 * *load + if self.corrected { c_plain } else { cw });
    }
}

impl Simulation {
    /// Contacts, the wall and gravity at the current positions and velocities into `force`
    /// (`damping_force` the dashpot's share, with the dry limit on), and, with the drag before the
    /// kick, the drag of the next step into `drag_force` (pairs and wall; not part of `force`,
    /// see `step`). Returns the
    /// drag's load L (module doc). With `corrected`, the drag is [`corrected_drag`]'s (the predictor), and the
    /// lubricated pairs and the wall's coefficients are kept for its second (`apply_corrected_drag`).
    pub(super) fn explicit_pass(&mut self, corrected: bool) -> f64 {
        let par = self.parallel();
        let after_kick = self.drag_after_kick();
        let Simulation {
            model,
            particles,
            neighbours,
            force,
            damping_force,
            drag_force,
            drag_after_force,
            drag_load,
            pairs,
            blocks,
            wall,
            lub,
            inverse_mass,
            ..
        } = self;
        let (x, v, rad, mass) =
            (&particles.position_m, &particles.velocity_m_s, &particles.radius_m, &particles.mass_kg);
        let nl = &*neighbours;
        let damped = model.dry_damping.is_some();
        let st = lub.as_mut().expect("lubrication state");
        let (dt, inverse_mass) = (model.dt_s, &*inverse_mass);
        let half_dt = 0.5 * dt;
        // After the kick the drag acts on v + dt F/m, the kick of the forces this pass is about
        // to compute; it takes the kick of the last ones, whose difference is the step's own
        // change of F: a second-order error in the velocity the drag sees, none at all for a
        // pair pressed at a steady force (module doc).
        if after_kick {
            let f = &*force;
            each(par, &mut st.drag_velocity, |i, u| *u = v[i] + f[i] * (dt * inverse_mass[i]));
        }
        let vd: &[V3] = if after_kick { &st.drag_velocity } else { v };
        // One block of all rows serially; threaded, a block per thread (`row_blocks.rs`).
        let (ranges, crossing) = blocks.for_pass(par, nl, pairs, x.len());
        ExplicitBlock::set_rows(&mut st.blocks, &ranges);
        let input = Inputs {
            x,
            v,
            vd,
            nl,
            laws: &pairs.lubrication,
            extra: &pairs.explicit,
            half_dt,
            split: after_kick,
            wall: WallPass {
                x,
                v,
                vd,
                rad,
                mass,
                inverse_mass,
                wall,
                wall_law: &st.wall_law,
                damped,
                corrected,
                g: model.gravity_m_s2,
                dt,
                half_dt,
            },
        };
        let block = match (damped, corrected, par) {
            (true, false, false) => Inputs::block::<true, false, false>,
            (false, false, false) => Inputs::block::<false, false, false>,
            (true, true, false) => Inputs::block::<true, true, false>,
            (false, true, false) => Inputs::block::<false, true, false>,
            (true, false, true) => Inputs::block::<true, false, true>,
            (false, false, true) => Inputs::block::<false, false, true>,
            (true, true, true) => Inputs::block::<true, true, true>,
            (false, true, true) => Inputs::block::<false, true, true>,
        };
        let outs = blocks_of(&ranges, force)
            .into_iter()
            .zip(blocks_of(&ranges, damping_force))
            .zip(blocks_of(&ranges, drag_force))
            .zip(blocks_of(&ranges, drag_after_force))
            .zip(blocks_of(&ranges, drag_load))
            .zip(blocks_of(&ranges, &mut st.wall_c))
            .map(|(((((force, damping), drag), drag_after), load), wall_c)| BlockOut {
                force,
                damping,
                drag,
                drag_after,
                load,
                wall_c,
            });
        let parts: Vec<_> = st.blocks.iter_mut().zip(outs).enumerate().collect();
        let largest = if par {
            team::for_each_part(parts, |(b, (scratch, out))| block(&input, &crossing[b], scratch, out))
        } else {
            parts.into_iter().map(|(b, (scratch, out))| block(&input, &crossing[b], scratch, out)).collect()
        };
        largest.into_iter().fold(0.0, f64::max)
    }
}
