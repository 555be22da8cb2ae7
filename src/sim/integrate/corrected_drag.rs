//! The corrected scheme: each pair's explicit drag as a predictor, then fixed-point steps of the
//! coupled backward Euler v′ = v − dt M⁻¹C v′ over the lubricated pairs the force pass kept
//! (two after the kick, one before); see `explicit_drag.rs` for the scheme's accuracy.

use super::drag_stages::{split, SDIRK_GAMMA};
use super::explicit_drag::{ExplicitBlock, PairDrag};
use super::pair_cache::{ExplicitConst, LubConst};
use super::row_blocks::blocks_of;
use super::solve::drag_term;
use super::sums::{each, each2, sum2_each, sum2_each3};
use super::{Simulation, V3};
use crate::sim::team;
use std::ops::Range;

/// One pair's drag for the corrected scheme: the per-pair drag (the predictor; before and after
/// the drift with `split_on`, the stages' predictors, else the whole step's before it), with
/// the plain coefficient c in place of the load (the load of the correction, whose contraction it
/// bounds), and the pair's weight w = c/|d|² (0 beyond the cut-off; with `split_on` both
/// stages' γc/|d|², `drag_stages.rs`) and line of centres at mid-step `dm`, kept for the
/// correction.
#[inline(always)]
pub(super) fn corrected_drag(
    d: V3,
    dv: V3,
    l: &LubConst,
    e: &ExplicitConst,
    half_dt: f64,
    split_on: bool,
) -> (PairDrag, f64, V3) {
    let dm = d + dv * half_dt;
    let dist2m = dm.norm_squared();
    if dist2m > 0.0 {
        let dist = dist2m.sqrt();
        let gap = dist - l.sum_radius_m;
        if split_on {
            let along = dm.dot(&dv);
            let s = split(&l.law, gap, 2.0 * half_dt * along / dist, e.step_over_reduced_mass);
            let per_d = along / dist2m;
            let inv_d2 = 1.0 / dist2m;
            return (
                (dm * (-s.alone_stage * per_d), dm * (-s.alone_stage2 * per_d), s.c),
                s.stage * inv_d2,
                dm,
            );
        }
        if gap >= l.law.cutoff_gap_m() {
            return ((V3::zeros(), V3::zeros(), 0.0), 0.0, dm);
        }
        let w = l.law.weight_over_distance2(gap, dist2m);
        let w_step = l.law.weight_over_step(gap, dist2m, e.step_over_reduced_mass);
        ((dm * (-w_step * dm.dot(&dv)), V3::zeros(), w * dist2m), w, dm)
    } else {
        ((V3::zeros(), V3::zeros(), f64::INFINITY), 0.0, dm)
    }
}

/// Block b's part `out` (indexed from its first row) of a fixed-point step from `p`: the kept
/// pairs that cross into it from earlier blocks, then its rows, each pair's term added to i and
/// subtracted from j as it goes, each row finished by `finish(i, p_i, its pair sum)`: the serial
/// product's order (`pair_product`, `row_blocks.rs`).
pub(super) fn fixed_point_block<const BLOCKED: bool>(
    blocks: &[ExplicitBlock],
    b: usize,
    p: &[V3],
    out: &mut [V3],
    finish: &(impl Fn(usize, &V3, V3) -> V3 + Sync),
) {
    let ExplicitBlock { rows, active, active_start, .. } = &blocks[b];
    // Serially (one block from row 0) the offsets vanish at compile time.
    let lo = if BLOCKED { rows.start } else { 0 };
    out.iter_mut().for_each(|o| *o = V3::zeros());
    for earlier in &blocks[..b] {
        for &(i, a) in &earlier.crossing {
            let pair = &earlier.active[a as usize];
            let j = pair.j as usize;
            if rows.contains(&j) {
                out[j - lo] -= drag_term(pair.w, &pair.d, p[i as usize] - p[j]);
            }
        }
    }
    for i in rows.clone() {
        let pi = p[i];
        let mut acc = out[i - lo];
        for a in &active[active_start[i - lo] as usize..active_start[i - lo + 1] as usize] {
            let j = a.j as usize;
            let t = drag_term(a.w, &a.d, pi - p[j]);
            acc += t;
            if let Some(o) = out.get_mut(j - lo) {
                *o -= t;
            }
        }
        out[i - lo] = finish(i, &pi, acc);
    }
}

/// `out` = [`fixed_point_block`] of every block, by thread when there are several: the kept
/// pairs' product with `p`, each row finished by `finish` (the fixed-point steps', and the
/// threaded solve's A p).
pub(super) fn blocks_product(
    blocks: &[ExplicitBlock],
    p: &[V3],
    out: &mut [V3],
    finish: &(impl Fn(usize, &V3, V3) -> V3 + Sync),
) {
    let ranges: Vec<Range<usize>> = blocks.iter().map(|b| b.rows.clone()).collect();
    let parts: Vec<_> = blocks_of(&ranges, out).into_iter().enumerate().collect();
    if parts.len() == 1 {
        parts.into_iter().for_each(|(b, out)| fixed_point_block::<false>(blocks, b, p, out, finish));
    } else {
        team::for_each_part(parts, |(b, out)| fixed_point_block::<true>(blocks, b, p, out, finish));
    }
}

impl Simulation {
    /// The corrected scheme's drag over the step, before the kick: the predictor
    /// v₁ = v + dt D₁/m with D₁ the last force pass's per-pair drag (`explicit_pass` with
    /// `corrected`), then one fixed-point step of the coupled backward Euler v′ = v − dt M⁻¹C v′
    /// from it, v′ = v − dt M⁻¹C v₁, the drag of the same pairs and wall at v₁; the kinetic
    /// energy this removes is booked as dissipated (as the solve's).
    pub(super) fn apply_corrected_drag(&mut self, par: bool) {
        self.predict_drag(par);
        self.fixed_point_step(true);
        self.commit_drag(par);
    }

    /// The predictor v₁ = v + dt D/m into `st.p`, D the last force pass's per-pair drag.
    pub(super) fn predict_drag(&mut self, par: bool) {
        let dt = self.model.dt_s;
        let st = self.lub.as_mut().expect("lubrication state");
        let (d1, inv_m, v) = (&self.drag_force, &self.inverse_mass, &self.particles.velocity_m_s);
        each(par, &mut st.p, |i, v1| *v1 = v[i] + d1[i] * (dt * inv_m[i]));
    }

    /// The half kick v ← v + h F/m and the predictor v₁ = v + dt D/m into `st.p` in one pass
    /// over the particles (the same bits as [`Simulation::kick`] then [`Self::predict_drag`]: the
    /// predictor reads each kicked velocity as it is written). Only without the dry limit's
    /// dashpot, whose kick also books its work (`kick_work`).
    pub(super) fn kick_and_predict_drag(&mut self, h: f64, par: bool) {
        debug_assert!(self.damping_force.is_empty());
        let dt = self.model.dt_s;
        let st = self.lub.as_mut().expect("lubrication state");
        let (f, d1, inv_m) = (&self.force, &self.drag_force, &self.inverse_mass);
        each2(par, &mut self.particles.velocity_m_s, &mut st.p, |i, v, v1| {
            *v += f[i] * (h * inv_m[i]);
            *v1 = *v + d1[i] * (dt * inv_m[i]);
        });
    }

    /// The explicit schemes after the half kick (`Numerics::drag_after_kick`), from the
    /// predictor v₁ = v + dt D/m in `st.p` ([`Self::kick_and_predict_drag`] or
    /// [`Self::predict_drag`]), D the last force pass's per-pair drag, taken at the velocities
    /// that pass predicted for after this kick (`explicit_pass`): the per-pair scheme's v_b is
    /// v₁. The corrected scheme's v₁ predicts the solve's first stage (`drag_stages.rs`),
    /// y₁ = v_a − dt M⁻¹C_γ y₁, and two fixed-point steps improve it (each multiplying its
    /// error by −dt M⁻¹C_γ); the second stage y₂ = y₁ − dt M⁻¹C_γ y₂ takes two more from its
    /// per-pair predictor v_a + dt D₂/m (both exact for a particle or pair alone). Then v_b = γ y₁ + (1 − γ) y₂ in `st.p` for
    /// `kick_drag_drift` to take, the step's end (1 + √2) y₂ − √2 y₁ in `st.q`, and v_a in
    /// `st.kicked` for the booking.
    pub(super) fn apply_explicit_drag_after_kick(&mut self, corrected: bool, par: bool) {
        if !corrected {
            return;
        }
        self.fixed_point_step(true);
        self.fixed_point_step(false);
        {
            let dt = self.model.dt_s;
            let st = self.lub.as_mut().expect("lubrication state");
            let (d2, inv_m) = (&self.drag_after_force, &self.inverse_mass);
            let v = &mut self.particles.velocity_m_s;
            sum2_each3(par, v, &mut st.kicked, &mut st.p, |i, v, kicked, p| {
                let y1 = *p;
                *kicked = *v;
                *p = *v + d2[i] * (dt * inv_m[i]);
                *v = y1;
                (0.0, 0.0)
            });
        }
        self.fixed_point_step(true);
        self.fixed_point_step(false);
        let (g, r2) = (SDIRK_GAMMA, std::f64::consts::SQRT_2);
        let st = self.lub.as_mut().expect("lubrication state");
        let y1 = &self.particles.velocity_m_s;
        each2(par, &mut st.p, &mut st.q, |i, p, q| {
            let y2 = *p;
            *p = y1[i] * g + y2 * (1.0 - g);
            *q = y2 * (1.0 + r2) - y1[i] * r2;
        });
    }

    /// The explicit schemes' drag after the drift, from the drift's velocities v_b (the
    /// particles'): the per-pair scheme's v = v_b + dt D_B/m with D_B the last force pass's
    /// per-pair after-drift drag, the corrected scheme's the step's end it kept in `st.q`. Then
    /// v ← the result and the step's drag impulse booked as dissipated: Σ m v_b·(v_a − v), v_a
    /// the kicked velocities before the drag (`LubState::kicked`), the work of the drag's
    /// impulse at the drift's velocity (for one pair dt c u_b², never negative).
    pub(super) fn drag_after_drift_explicit(&mut self, corrected: bool, par: bool) {
        let dt = self.model.dt_s;
        let st = self.lub.as_mut().expect("lubrication state");
        if !corrected {
            let (d, inv_m, v) = (&self.drag_after_force, &self.inverse_mass, &self.particles.velocity_m_s);
            each(par, &mut st.q, |i, end| *end = v[i] + d[i] * (dt * inv_m[i]));
        }
        let Simulation { particles, dissipated_lubrication_j, .. } = self;
        let (mass, result, kicked) = (&particles.mass_kg, &st.q, &st.kicked);
        let (work, _) = sum2_each(par, &mut particles.velocity_m_s, |i, v| {
            let v_b = *v;
            *v = result[i];
            (mass[i] * v_b.dot(&(kicked[i] - *v)), 0.0)
        });
        *dissipated_lubrication_j += work;
    }

    /// One fixed-point step of the coupled backward Euler, v″ = v − dt M⁻¹C v′ with the drag of
    /// the kept pairs and the wall at v′: from `st.p` into `st.q` (`from_p`), or back; by the
    /// explicit pass's blocks (threaded when it was), the same bits. The drag's two stages
    /// (`drag_stages.rs`) take the same steps, whose matrix they share.
    fn fixed_point_step(&mut self, from_p: bool) {
        let dt = self.model.dt_s;
        let Simulation { particles, lub, inverse_mass, .. } = self;
        let st = lub.as_mut().expect("lubrication state");
        let wall_c = &st.wall_c;
        let (inv_m, v) = (&*inverse_mass, &particles.velocity_m_s);
        let (from, to) = if from_p { (&st.p, &mut st.q) } else { (&st.q, &mut st.p) };
        // D = −C v′, the wall's −c_w v′_z included.
        let finish = |i: usize, v1: &V3, pair_part: V3| {
            let mut d = -pair_part;
            d.z -= wall_c[i] * v1.z;
            v[i] + d * (dt * inv_m[i])
        };
        blocks_product(&st.blocks, from, to, &finish);
    }

    /// The velocities ← the corrected scheme's result before the kick (in `st.q`), the kinetic
    /// energy it removes booked as dissipated.
    fn commit_drag(&mut self, par: bool) {
        let Simulation { particles, lub, dissipated_lubrication_j, .. } = self;
        let st = lub.as_mut().expect("lubrication state");
        let (mass, q) = (&particles.mass_kg, &st.q);
        let (ke_change, _) = sum2_each(par, &mut particles.velocity_m_s, |i, vi| {
            let before = vi.norm_squared();
            *vi = q[i];
            (0.5 * mass[i] * (before - vi.norm_squared()), 0.0)
        });
        *dissipated_lubrication_j += ke_change;
    }
}
