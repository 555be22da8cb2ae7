//! The solved drag over all lubricated pairs and the wall, by preconditioned conjugate
//! gradients: the two SDIRK stages (M + dt γC) y = M y_prev after the kick (`drag_stages.rs`),
//! or backward Euler (M + dt C) v′ = M v with the drag before the kick.

use super::corrected_drag::blocks_product;
use super::drag_scheme::LubState;
use super::drag_stages::{split, SDIRK_GAMMA};
use super::solve_blocks;
use super::sums::{dot, each, sum2_each, sum2_each2, sum2_each3, SUM_CHUNK};
use super::sym3::{sym_inverse, sym_mul, Sym};
use super::{explicit_drag, row_blocks, Simulation, SolverStats, V3};
use crate::sim::team;

/// The lubrication solve rebuilds its block-Jacobi preconditioner every this many solves and
/// reuses it between: any symmetric positive definite preconditioner leaves the solution as it
/// is (only the iteration count can change), and its set-up was a third of the solve's pair
/// work. The drag of a pair changes by at most ~20 % a step (its gap against R_l at 1 m/s).
pub(super) const PRECONDITIONER_REFRESH_SOLVES: u64 = 8;

/// A particle's vectors of the conjugate-gradient iterations, side by side (each iteration's
/// pass over particles reads and writes all of them). The right-hand side M v is formed where it
/// is read, and the starting guesses are kept apart ([`WarmStart`]), so that the iterations
/// stream only what they use.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct CgRow {
    /// The iterate.
    pub(super) x: V3,
    /// The residual b − A x.
    pub(super) r: V3,
    /// The preconditioned residual.
    pub(super) z: V3,
}

/// A particle's corrections of the last two solved steps, from which the next step's stages
/// start ([`WarmStart::guess`]).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct WarmStart {
    /// The first stage's y₁ − v_a (backward Euler's v′ − v), last solve.
    pub(super) first: V3,
    /// The second stage's y₂ − y₁ (`drag_stages.rs`), last solve.
    pub(super) second: V3,
    /// The same, the solve before.
    pub(super) first_earlier: V3,
    pub(super) second_earlier: V3,
}

impl WarmStart {
    /// A stage's starting correction from its `last` and `earlier` ones: their linear
    /// extrapolation to this step (`extrapolate`), else the last. The drag's correction follows
    /// the drop's motion smoothly while the same pairs stay lubricated: from the extrapolation a
    /// packed drop at 10 Pa·s took about half the iterations over its two-stage steps; in the
    /// 2D bounce of 43 discs, whose few pairs come and go, the last was often the closer
    /// (`docs/performance-log.md`), so each stage takes the guess that was closer at its last
    /// solve ([`WarmStart::extrapolation_gain`]).
    #[inline(always)]
    fn guess(last: V3, earlier: V3, extrapolate: bool) -> V3 {
        if extrapolate {
            last + (last - earlier)
        } else {
            last
        }
    }

    /// How much closer to a stage's solved correction `solved` the extrapolated guess came than
    /// the last correction, m |c − c_last|² − m |c − c_extrapolated|² (summed over particles:
    /// above 0 when the extrapolation was the better start), for a particle of mass `m`.
    #[inline(always)]
    fn extrapolation_gain(solved: V3, last: V3, earlier: V3, m: f64) -> f64 {
        m * ((solved - last).norm_squared() - (solved - Self::guess(last, earlier, true)).norm_squared())
    }
}

/// The warm start's choice per stage: whether each stage extrapolates (`WarmStart::guess`).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct WarmChoice {
    /// Solved steps in a row up to the last: the corrections extrapolate from the second on.
    pub(super) consecutive_solves: u64,
    /// The first stage's last solve was closer to the extrapolated guess than to the last.
    pub(super) first: bool,
    /// The same for the second stage.
    pub(super) second: bool,
}

/// The lubrication term of one pair in A p: c n (n · (p_i − p_j)).
#[inline(always)]
pub(super) fn drag_term(c: f64, n: &V3, dp: V3) -> V3 {
    n * (c * n.dot(&dp))
}

/// out_i = finish(i, p_i, Σ_j c_ij n nᵀ (p_i − p_j)) over particle i's lubricated pairs (the
/// pair part of C p), and Σ p·out chunked as [`sum`]. Over the pairs the solve's set-up kept in
/// `blocks` (`solve_blocks.rs`): serially one block, its p·out summed as it goes; threaded, a
/// block per thread as the fixed-point steps (`explicit_drag::blocks_product`). The same bits.
#[inline]
pub(super) fn pair_product(
    par: bool,
    blocks: &[explicit_drag::ExplicitBlock],
    p: &[V3],
    out: &mut [V3],
    finish: impl Fn(usize, &V3, V3) -> V3 + Sync + Send,
) -> f64 {
    let n = p.len();
    if !par {
        let (act, active_start) = (&blocks[0].active, &blocks[0].active_start);
        out.iter_mut().for_each(|o| *o = V3::zeros());
        // Row i's value is final once its row is done (later rows touch only j > i), so p·out
        // is summed as it goes, in `sum`'s chunks.
        let mut total = 0.0;
        for start in (0..n).step_by(SUM_CHUNK) {
            let mut chunk = 0.0;
            for i in start..(start + SUM_CHUNK).min(n) {
                let pi = p[i];
                let mut acc = out[i];
                for a in &act[active_start[i] as usize..active_start[i + 1] as usize] {
                    let j = a.j as usize;
                    let t = drag_term(a.w, &a.d, pi - p[j]);
                    acc += t;
                    out[j] -= t;
                }
                let qi = finish(i, &pi, acc);
                out[i] = qi;
                chunk += pi.dot(&qi);
            }
            total += chunk;
        }
        total
    } else {
        blocks_product(blocks, p, out, &finish);
        dot(par, p, out)
    }
}

impl Simulation {
    /// Backward-Euler lubrication: solve (M + dt C) v′ = M v by preconditioned conjugate gradients.
    ///
    /// The pair pass that finds the lubricated pairs also accumulates the preconditioner and the
    /// first product A x₀ (it reads every pair once instead of twice), and the passes over
    /// particles are fused (each computes every per-particle value it can from what it reads).
    pub(super) fn solve_lubrication(&mut self, par: bool) {
        // After explicit steps the preconditioner and the corrections belong to positions long
        // gone.
        let stale = self.last_solve_step.is_none_or(|s| s + 1 != self.steps);
        let Simulation {
            model,
            particles,
            neighbours,
            lub,
            solver,
            dissipated_lubrication_j,
            pairs,
            blocks,
            ..
        } = self;
        let lm = model.lubrication.as_ref().expect("lubrication on");
        let st = lub.as_mut().expect("lubrication state");
        let dt = model.dt_s;
        let nl = &*neighbours;
        let n = particles.len();
        let (x, rad, mass) = (&particles.position_m, &particles.radius_m, &particles.mass_kg);
        let split_on = lm.numerics.drag_after_kick;
        let LubState {
            blocks: kept,
            wall_law,
            wall_c,
            midpoint: xm,
            precond,
            rows,
            warm,
            warm_choice: choice,
            p,
            q,
            kicked,
            solved_any,
            ..
        } = st;
        if split_on {
            // v_a, kept while the stages run.
            let v = &particles.velocity_m_s;
            each(par, kicked, |i, k| *k = v[i]);
        }
        // Start from x₀ = v + the correction guessed from the last two (p = x₀, the vector A
        // is first applied to); the kinetic energy and ‖b‖ on the way.
        choice.consecutive_solves = if stale { 0 } else { choice.consecutive_solves + 1 };
        // The guesses can be compared once both corrections are the two last steps'.
        let comparable = choice.consecutive_solves >= 2;
        let extrapolate = comparable && choice.first;
        let (ke_before, b_norm2) = {
            let v = &particles.velocity_m_s;
            sum2_each3(par, rows, p, warm, |i, row, pi, w| {
                let vi = v[i];
                row.x = vi + WarmStart::guess(w.first, w.first_earlier, extrapolate);
                *pi = row.x;
                (0.5 * mass[i] * vi.norm_squared(), mass[i] * mass[i] * vi.norm_squared())
            })
        };
        // Pair weights and separations at the positions predicted for mid-step, x + (dt/2) v:
        // the drag then follows the gap by the midpoint rule, which keeps the approach law
        // second-order in the step.
        let h = 0.5 * dt;
        {
            let v = &particles.velocity_m_s;
            each(par, xm, |i, m| *m = x[i] + v[i] * h);
        }
        let xm = &*xm;
        if split_on {
            let v = &particles.velocity_m_s;
            each(par, wall_c, |i, wc| {
                *wc = split(&wall_law[i], xm[i].z - rad[i], dt * v[i].z, dt / mass[i]).stage;
            });
        } else {
            each(par, wall_c, |i, wc| *wc = wall_law[i].coefficient(xm[i].z - rad[i]));
        }
        let refresh = stale || solver.solves % PRECONDITIONER_REFRESH_SOLVES == 0;
        // The lubricated pairs kept by blocks of rows (one serially, `solve_blocks.rs`), each
        // pair's preconditioner block and drag on x₀ added to i and subtracted from j: the
        // later passes read only them.
        let (ranges, crossing) = blocks.for_pass(par, nl, pairs, n);
        explicit_drag::ExplicitBlock::set_rows(kept, &ranges);
        let setup = solve_blocks::Setup {
            nl,
            laws: &pairs.lubrication,
            extra: &pairs.explicit,
            midpoint: xm,
            velocity: &particles.velocity_m_s,
            split: split_on,
            start: &*p,
            mass,
            dt,
            refresh,
        };
        let parts: Vec<_> = kept
            .iter_mut()
            .zip(row_blocks::blocks_of(&ranges, precond))
            .zip(row_blocks::blocks_of(&ranges, q))
            .enumerate()
            .collect();
        let lubricated: Vec<bool> = if par {
            team::for_each_part(parts, |(b, ((s, pc), q))| setup.block::<true>(&crossing[b], s, pc, q))
        } else {
            parts.into_iter().map(|(b, ((s, pc), q))| setup.block::<false>(&crossing[b], s, pc, q)).collect()
        };
        if !lubricated.contains(&true) && !wall_c.iter().any(|&c| c > 0.0) {
            warm.iter_mut().for_each(|w| *w = WarmStart::default());
            *solved_any = false;
            return;
        }
        let (wc, kept, q_pairs, v) = (&*wall_c, &*kept, &*q, &particles.velocity_m_s);
        // A p = M p + dt (C p + the wall's β μ term), from the pair part of C p.
        let finish = |i: usize, pi: &V3, pair_part: V3| -> V3 {
            let mut acc = pair_part;
            acc.z += wc[i] * pi.z;
            pi * mass[i] + acc * dt
        };
        // The preconditioner (M + dt Σ w d dᵀ + the wall, inverted), r = b − A x₀, z = P r,
        // p = z.
        let (rr, rz) = sum2_each3(par, rows, p, precond, |i, row, pi, pc| {
            let (mut bi, pair_part) = (*pc, q_pairs[i]);
            if refresh {
                bi[2] += dt * wc[i];
                let m = mass[i];
                *pc = sym_inverse(&bi, || [1.0 / m, 1.0 / m, 1.0 / m, 0.0, 0.0, 0.0]);
            }
            row.r = v[i] * mass[i] - finish(i, &row.x, pair_part);
            row.z = sym_mul(pc, &row.r);
            *pi = row.z;
            (row.r.norm_squared(), row.r.dot(&row.z))
        });
        let apply = |p: &[V3], out: &mut [V3]| -> f64 { pair_product(par, kept, p, out, finish) };
        let tol = lm.numerics.solver_tolerance * b_norm2.sqrt();
        let (iterations, converged) = conjugate_gradients(
            par,
            rows,
            p,
            q,
            precond,
            rr,
            rz,
            tol,
            lm.numerics.solver_max_iterations,
            apply,
        );
        let v = &mut particles.velocity_m_s;
        let (ke_after, gain) = sum2_each3(par, rows, v, warm, |i, row, vi, w| {
            let solved = row.x - *vi;
            let gain = WarmStart::extrapolation_gain(solved, w.first, w.first_earlier, mass[i]);
            w.first_earlier = w.first;
            w.first = solved;
            *vi = row.x;
            (0.5 * mass[i] * vi.norm_squared(), gain)
        });
        choice.first = comparable && gain > 0.0;
        // With the stages the drag is booked after the second (`solve_second_stage`).
        if !split_on {
            *dissipated_lubrication_j += ke_before - ke_after;
        }
        *solved_any = true;
        solver.count(iterations, converged);
    }

    /// The solve's second stage (`drag_stages::SDIRK_GAMMA`): (M + dt C_γ) y₂ = M y₁ by the same
    /// conjugate gradients over the pairs and wall the first stage kept, with its
    /// preconditioner (any symmetric positive definite one leaves the solution as it is), from
    /// y₁ + the correction guessed from the last two steps' ([`WarmStart::guess`]). Then
    /// v = v_b = γ y₁ + (1 − γ) y₂ for the drift, the step's end (1 + √2) y₂ − √2 y₁ kept for
    /// [`Simulation::end_solved_step`], and the drag booked
    /// as dissipated at the drift's velocity: at the stages' exact solutions the impulse is
    /// M (v_a − v) = dt C v_b, so the booking dt v_bᵀC v_b is a sum of squares, never negative,
    /// and free of the solves' residuals, which are relative to ‖M v‖ and so to the drop's whole
    /// motion (booked as M (v_a − v) they made the dissipation fall by 6e-5 E0 in a 2D drop's
    /// free flight at the default tolerance).
    pub(super) fn solve_second_stage(&mut self, par: bool) {
        let Simulation { model, particles, lub, solver, dissipated_lubrication_j, .. } = self;
        let st = lub.as_mut().expect("lubrication state");
        if !st.solved_any {
            return;
        }
        let lm = model.lubrication.as_ref().expect("lubrication on");
        let dt = model.dt_s;
        let mass = &particles.mass_kg;
        let LubState { blocks: kept, wall_c, precond, rows, warm, warm_choice: choice, p, q, kicked, .. } =
            st;
        let comparable = choice.consecutive_solves >= 2;
        let extrapolate = comparable && choice.second;
        let b_norm2 = {
            let v = &particles.velocity_m_s;
            sum2_each3(par, rows, p, warm, |i, row, pi, w| {
                let vi = v[i];
                row.x = vi + WarmStart::guess(w.second, w.second_earlier, extrapolate);
                *pi = row.x;
                (mass[i] * mass[i] * vi.norm_squared(), 0.0)
            })
            .0
        };
        let (wc, kept) = (&*wall_c, &*kept);
        let finish = |i: usize, pi: &V3, pair_part: V3| -> V3 {
            let mut acc = pair_part;
            acc.z += wc[i] * pi.z;
            pi * mass[i] + acc * dt
        };
        // r = b − A x₀, z = P r, p = z.
        pair_product(par, kept, p, q, finish);
        let pc = &*precond;
        let (rr, rz) = {
            let (q, v) = (&*q, &particles.velocity_m_s);
            sum2_each2(par, rows, p, |i, row, pi| {
                row.r = v[i] * mass[i] - q[i];
                row.z = sym_mul(&pc[i], &row.r);
                *pi = row.z;
                (row.r.norm_squared(), row.r.dot(&row.z))
            })
        };
        let apply = |p: &[V3], out: &mut [V3]| -> f64 { pair_product(par, kept, p, out, finish) };
        let tol = lm.numerics.solver_tolerance * b_norm2.sqrt();
        let (iterations, converged) = conjugate_gradients(
            par,
            rows,
            p,
            q,
            precond,
            rr,
            rz,
            tol,
            lm.numerics.solver_max_iterations,
            apply,
        );
        let (g, r2) = (SDIRK_GAMMA, std::f64::consts::SQRT_2);
        let (gain, _) = {
            let (rows, v) = (&*rows, &particles.velocity_m_s);
            sum2_each(par, warm, |i, w| {
                let solved = rows[i].x - v[i];
                let gain = WarmStart::extrapolation_gain(solved, w.second, w.second_earlier, mass[i]);
                w.second_earlier = w.second;
                w.second = solved;
                (gain, 0.0)
            })
        };
        choice.second = comparable && gain > 0.0;
        let v = &mut particles.velocity_m_s;
        sum2_each3(par, rows, v, kicked, |_, row, vi, end| {
            let (y1, y2) = (*vi, row.x);
            *vi = y1 * g + y2 * (1.0 - g);
            *end = y2 * (1.0 + r2) - y1 * r2;
            (0.0, 0.0)
        });
        let v_b = &particles.velocity_m_s;
        let c_gamma = |i: usize, pi: &V3, pair_part: V3| -> V3 { pair_part + V3::z() * (wc[i] * pi.z) };
        let quadratic = pair_product(par, kept, v_b, q, c_gamma);
        *dissipated_lubrication_j += dt * quadratic / g;
        // The step was counted by its first solve; its iterations are both stages'.
        solver.count(iterations, converged);
        solver.solves -= 1;
    }

    /// After the drift with v_b: the solved step's end velocity, kept by
    /// [`Simulation::solve_second_stage`].
    pub(super) fn end_solved_step(&mut self, par: bool) {
        let Simulation { particles, lub, .. } = self;
        let st = lub.as_mut().expect("lubrication state");
        if !st.solved_any {
            return;
        }
        let end = &st.kicked;
        each(par, &mut particles.velocity_m_s, |i, v| *v = end[i]);
    }
}

impl SolverStats {
    /// One solve of `iterations`, `converged` or stopped at the limit.
    fn count(&mut self, iterations: u64, converged: bool) {
        self.solves += 1;
        self.iterations += iterations;
        self.max_iterations = self.max_iterations.max(iterations);
        if !converged {
            self.unconverged += 1;
        }
    }
}

/// Preconditioned conjugate gradients from the rows' x, r = b − A x and z = P r with p = z,
/// `rr` = |r|² and `rz` = r·z, until |r| ≤ `tol` or `max_iterations`; `apply(p, q)` sets q = A p
/// and returns p·q. Returns the iterations and whether it converged.
#[allow(clippy::too_many_arguments)]
fn conjugate_gradients(
    par: bool,
    rows: &mut [CgRow],
    p: &mut [V3],
    q: &mut [V3],
    pc: &[Sym],
    rr: f64,
    mut rz: f64,
    tol: f64,
    max_iterations: usize,
    apply: impl Fn(&[V3], &mut [V3]) -> f64,
) -> (u64, bool) {
    let mut iterations = 0u64;
    let mut converged = rr.sqrt() <= tol;
    if !converged {
        while iterations < max_iterations as u64 {
            let pq = apply(p, q);
            if pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            // x += α p, r −= α q, z = P r (used only if not converged).
            let (rr, rz_new) = {
                let (p, q) = (&*p, &*q);
                sum2_each(par, rows, |i, row| {
                    row.x += p[i] * alpha;
                    row.r -= q[i] * alpha;
                    row.z = sym_mul(&pc[i], &row.r);
                    (row.r.norm_squared(), row.r.dot(&row.z))
                })
            };
            iterations += 1;
            if rr.sqrt() <= tol {
                converged = true;
                break;
            }
            let beta = rz_new / rz;
            rz = rz_new;
            let rows = &*rows;
            each(par, p, |i, pi| *pi = rows[i].z + *pi * beta);
        }
    }
    (iterations, converged)
}
