//! The lubrication solve's pair passes by blocks of rows (`row_blocks.rs`): its set-up (the
//! lubricated pairs at mid-step, the preconditioner's blocks and the drag on the starting guess)
//! and its matrix–vector product, one code path for one block and for many.
//!
//! Each block first takes the pairs that cross into it from earlier blocks, in row order, then
//! its own rows, scattering to its own particles only, so every particle's sum is added in the
//! serial order: the same bits on any thread count. The set-up keeps each block's lubricated
//! pairs (`ExplicitBlock::active`, rows at `active_start`, those whose partner lies beyond the
//! block in `crossing`), which the product then walks as the corrected scheme's fixed-point
//! steps do (`corrected_drag::fixed_point_block`). Solved steps thread from
//! `PARALLEL_MIN_PAIRS_SOLVED` pairs.

use super::drag_stages::split;
use super::explicit_drag::ExplicitBlock;
use super::pair_cache::{ExplicitConst, LubConst, LubPair};
use super::solve::drag_term;
use super::sym3::{sym_add, sym_outer, Sym};
use super::V3;
use crate::sim::neighbours::NeighbourList;

/// What the solve's set-up pass reads.
pub(super) struct Setup<'a> {
    pub nl: &'a NeighbourList,
    pub laws: &'a [LubConst],
    /// dt/m* per pair.
    pub extra: &'a [ExplicitConst],
    /// The positions predicted for mid-step, where the pairs' weights are taken.
    pub midpoint: &'a [V3],
    /// The velocities the drag acts on (the gap's change over the step, for the stages).
    pub velocity: &'a [V3],
    /// The drag by the stages (`drag_stages.rs`): the weight γc/|d|², the cut-off crossing
    /// located; else the whole step's backward Euler.
    pub split: bool,
    /// The solve's starting guess x₀, on which the drag is first applied.
    pub start: &'a [V3],
    pub mass: &'a [f64],
    pub dt: f64,
    /// The preconditioner's blocks are accumulated this solve (else left as they are).
    pub refresh: bool,
}

impl Setup<'_> {
    /// The weight (both stages', with them) and separation of pair k = (i, j), centres `d`
    /// apart with |d|² = `dist2` inside its reach; lubricated if the weight is > 0.
    #[inline(always)]
    fn weight(&self, k: usize, i: usize, j: usize, d: V3, dist2: f64) -> (f64, V3) {
        let l = &self.laws[k];
        let dist = dist2.sqrt();
        let gap = dist - l.sum_radius_m;
        if self.split {
            // Coincident centres have no line of centres; any unit vector will do.
            let (n, scale) = if dist2 > 0.0 { (d, 1.0 / dist2) } else { (V3::z(), 1.0) };
            let along = if dist2 > 0.0 { n.dot(&(self.velocity[i] - self.velocity[j])) / dist } else { 0.0 };
            let s = split(&l.law, gap, self.dt * along, self.extra[k].step_over_reduced_mass);
            return (s.stage * scale, n);
        }
        if dist2 > 0.0 {
            (l.law.weight_over_distance2(gap, dist2), d)
        } else {
            (l.law.coefficient(gap), V3::z())
        }
    }

    /// One block: its particles' preconditioner blocks reset to the mass (when refreshed) and
    /// their drag on x₀ zeroed (`precond`, `q`, indexed from the block's first row), then the
    /// lubricated pairs that cross into it from earlier blocks (`crossing`: row, pair number, in
    /// row order), then its rows, whose lubricated pairs it keeps in `scratch`. Returns whether
    /// the block holds a lubricated pair.
    pub fn block<const BLOCKED: bool>(
        &self,
        crossing: &[(u32, u32)],
        scratch: &mut ExplicitBlock,
        precond: &mut [Sym],
        q: &mut [V3],
    ) -> bool {
        let Setup { nl, laws, midpoint: xm, start: p0, mass, dt, refresh, .. } = *self;
        let ExplicitBlock { rows, near, active, active_start, crossing: leaving, .. } = scratch;
        // Serially (one block from row 0) the offsets vanish at compile time.
        let (lo, hi) = (if BLOCKED { rows.start } else { 0 }, rows.end);
        if refresh {
            for (i, b) in rows.clone().zip(precond.iter_mut()) {
                *b = [mass[i], mass[i], mass[i], 0.0, 0.0, 0.0];
            }
        }
        q.iter_mut().for_each(|o| *o = V3::zeros());
        // The partners' side of the incoming pairs, in the serial pass's order.
        for &(i, k) in crossing {
            let (i, k) = (i as usize, k as usize);
            let j = nl.half_index[k] as usize;
            let d = xm[i] - xm[j];
            let dist2 = d.norm_squared();
            if dist2 >= laws[k].reach2_m2 {
                continue;
            }
            let (w, d) = self.weight(k, i, j, d, dist2);
            if w > 0.0 {
                if refresh {
                    sym_add(&mut precond[j - lo], &sym_outer(&d, dt * w));
                }
                q[j - lo] -= drag_term(w, &d, p0[i] - p0[j]);
            }
        }
        active.clear();
        active_start.clear();
        active_start.push(0);
        leaving.clear();
        for i in rows.clone() {
            let (mut bi, mut qi, pi, xi) = (precond[i - lo], q[i - lo], p0[i], xm[i]);
            // First the row's pairs within reach, without a branch (which pairs are is
            // unpredictable, and a mispredicted branch would serialise the square roots and
            // divisions that follow); then those, whose latencies now overlap.
            let row = nl.half_start[i] as usize..nl.half_start[i + 1] as usize;
            // Grown only: resizing to each row's length wrote the new slots every row.
            if near.len() < row.len() {
                near.resize(row.len(), (0, V3::zeros(), 0.0));
            }
            let mut found = 0;
            for k in row {
                let d = xi - xm[nl.half_index[k] as usize];
                let dist2 = d.norm_squared();
                near[found] = (k as u32, d, dist2);
                found += (dist2 < laws[k].reach2_m2) as usize;
            }
            for &(k, d, dist2) in &near[..found] {
                let k = k as usize;
                let j = nl.half_index[k] as usize;
                let (w, d) = self.weight(k, i, j, d, dist2);
                if w > 0.0 {
                    if BLOCKED && j >= hi {
                        leaving.push((i as u32, active.len() as u32));
                    }
                    active.push(LubPair { j: j as u32, w, d });
                    if refresh {
                        let o = sym_outer(&d, dt * w);
                        sym_add(&mut bi, &o);
                        if let Some(bj) = precond.get_mut(j - lo) {
                            sym_add(bj, &o);
                        }
                    }
                    let t = drag_term(w, &d, pi - p0[j]);
                    qi += t;
                    if let Some(qj) = q.get_mut(j - lo) {
                        *qj -= t;
                    }
                }
            }
            active_start.push(active.len() as u32);
            precond[i - lo] = bi;
            q[i - lo] = qi;
        }
        !active.is_empty()
    }
}
