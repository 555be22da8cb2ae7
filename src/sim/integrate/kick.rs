//! The kicks and the drift: v ← v + h F/m, x ← x + dt v, with the energy the dry-limit dashpot
//! and the drag take booked exactly; and the two orders of a step's first half (the drag after the
//! half kick, or before it).

use super::drag_scheme::DragScheme;
use super::sums::{each, each2, sum2_each3, SUM_CHUNK};
use super::{Simulation, V3};
use crate::sim::particles::Particles;
use crate::sim::team;
use std::time::Instant;

/// v ← v + h f/m with Σ part·(v + v′), chunked as [`sum`] (zipped slices, so that the loop
/// reads no bounds or captures); with `drift` = (x, dt), also x ← x + dt v′ in the same pass
/// (the kick before the drift: one pass over the velocities instead of two).
pub(super) fn kick_work(
    par: bool,
    v: &mut [V3],
    drift: Option<(&mut [V3], f64)>,
    f: &[V3],
    part: &[V3],
    inv_m: &[f64],
    h: f64,
) -> f64 {
    let chunk = |c: usize, vs: &mut [V3], xs: Option<(&mut [V3], f64)>| -> f64 {
        let lo = c * SUM_CHUNK;
        let mut s = 0.0;
        let kicks = vs.iter_mut().zip(&f[lo..]).zip(&part[lo..]).zip(&inv_m[lo..]);
        let mut kick = |v: &mut V3, f: &V3, fp: &V3, im: f64| {
            let before = *v;
            *v += f * (h * im);
            s += fp.dot(&(before + *v));
        };
        match xs {
            None => kicks.for_each(|(((v, f), fp), im)| kick(v, f, fp, *im)),
            Some((xs, dt)) => kicks.zip(xs).for_each(|((((v, f), fp), im), x)| {
                kick(v, f, fp, *im);
                *x += *v * dt;
            }),
        }
        s
    };
    // Threaded by whole chunks, not one part per thread (`part_sums.rs`) as the other sums:
    // cut in halves, a dry drop's kicks lose more to reading forces another core wrote than the
    // better balance gains (`docs/performance.md`).
    let parts: Vec<f64> = match (par, drift) {
        (true, None) => {
            team::for_each_part(v.chunks_mut(SUM_CHUNK).enumerate().collect(), |(c, vs)| chunk(c, vs, None))
        }
        (true, Some((x, dt))) => team::for_each_part(
            v.chunks_mut(SUM_CHUNK).zip(x.chunks_mut(SUM_CHUNK)).enumerate().collect(),
            |(c, (vs, xs))| chunk(c, vs, Some((xs, dt))),
        ),
        (false, None) => v.chunks_mut(SUM_CHUNK).enumerate().map(|(c, vs)| chunk(c, vs, None)).collect(),
        (false, Some((x, dt))) => v
            .chunks_mut(SUM_CHUNK)
            .zip(x.chunks_mut(SUM_CHUNK))
            .enumerate()
            .map(|(c, (vs, xs))| chunk(c, vs, Some((xs, dt))))
            .collect(),
    };
    parts.iter().fold(0.0, |a, b| a + b)
}

impl Simulation {
    /// v ← v + h F/m, and then x ← x + dt v if `drift_dt` = Some(dt), in the same pass. With
    /// the dry limit on, also the energy the kick removes through the
    /// dashpot: the kinetic energy changes by exactly h F·(v + v′)/2, which splits linearly over
    /// the parts of F, so the damping share removes −h F_damp·(v + v′)/2 (exact for the scheme,
    /// unlike the power at one velocity times dt).
    pub(super) fn kick(&mut self, h: f64, drift_dt: Option<f64>, par: bool) {
        let (f, fd, inv_m) = (&self.force, &self.damping_force, &self.inverse_mass);
        let Particles { velocity_m_s: v, position_m: x, .. } = &mut self.particles;
        if !fd.is_empty() {
            let drift = drift_dt.map(|dt| (x.as_mut_slice(), dt));
            self.dissipated_dashpot_j -= 0.5 * h * kick_work(par, v, drift, f, fd, inv_m, h);
        } else if let Some(dt) = drift_dt {
            each2(par, v, x, |i, v, x| {
                *v += f[i] * (h * inv_m[i]);
                *x += *v * dt;
            });
        } else {
            each(par, v, |i, v| *v += f[i] * (h * inv_m[i]));
        }
    }

    /// A step's first half with the drag before the kick (`numerics.drag_after_kick = false`,
    /// and every dry step): the drag by `scheme`, then the half kick and the drift in one pass.
    /// Returns when the drift ended (`t` is the step's start).
    pub(super) fn drag_kick_drift(&mut self, scheme: DragScheme, par: bool, t: Instant) -> Instant {
        let dt = self.model.dt_s;
        match scheme {
            DragScheme::PerPair => self.apply_explicit_drag(par),
            DragScheme::Corrected => self.apply_corrected_drag(par),
            DragScheme::Solved if self.lub.is_some() => {
                self.solve_lubrication(par);
                self.last_solve_step = Some(self.steps);
            }
            DragScheme::Solved => {}
        }
        let t1 = Instant::now();
        self.timing.lubrication_s += (t1 - t).as_secs_f64();
        self.kick(0.5 * dt, Some(dt), par);
        let t3 = Instant::now();
        self.timing.integration_s += (t3 - t1).as_secs_f64();
        t3
    }

    /// A step's first half with the drag after the kick (`Numerics::drag_after_kick`), by the
    /// stages of `drag_stages.rs`: the half kick to v_a, the drag to the drift's velocity v_b (by
    /// `scheme`), the drift with v_b, and v ← the step's end. The step's drag impulse
    /// J = M (v_a − v) is booked as dissipated at the drift's velocity (for one pair dt c u_b²,
    /// the solve's dt v_bᵀC v_b): never negative, and the kinetic + elastic + dissipated energy
    /// then closes as velocity Verlet's does (a pair pressed at a steady F creeps at u_b = F/c and
    /// the drag books F u_b dt, the work of F along the drift). Returns when the drift ended (`t`
    /// is the step's start).
    pub(super) fn kick_drag_drift(&mut self, scheme: DragScheme, par: bool, t: Instant) -> Instant {
        let dt = self.model.dt_s;
        let h = 0.5 * dt;
        let explicit = scheme != DragScheme::Solved;
        // The explicit schemes' predictor needs only the kicked velocity: one pass for both
        // (a pass over the particles saved), unless the dry limit's kick books its work.
        let fused = explicit && self.damping_force.is_empty();
        if fused {
            self.kick_and_predict_drag(h, par);
        } else {
            self.kick(h, None, par);
        }
        let t1 = Instant::now();
        self.timing.integration_s += (t1 - t).as_secs_f64();
        if explicit {
            if !fused {
                self.predict_drag(par);
            }
            self.apply_explicit_drag_after_kick(scheme == DragScheme::Corrected, par);
        } else {
            self.solve_lubrication(par);
            self.solve_second_stage(par);
            self.last_solve_step = Some(self.steps);
        }
        let t2 = Instant::now();
        self.timing.lubrication_s += (t2 - t1).as_secs_f64();
        let Simulation { particles, lub, .. } = self;
        let st = lub.as_mut().expect("lubrication state");
        let Particles { velocity_m_s: v, position_m: x, .. } = particles;
        if explicit {
            // The explicit schemes' v_b is in `p`: it replaces v_a, kept for the booking (by the
            // corrected scheme already), in the drift's pass.
            let v_b = &st.p;
            let keep = scheme != DragScheme::Corrected;
            sum2_each3(par, v, x, &mut st.kicked, |i, v, x, kicked| {
                if keep {
                    *kicked = *v;
                }
                *v = v_b[i];
                *x += *v * dt;
                (0.0, 0.0)
            });
        } else {
            let v = &*v;
            each(par, x, |i, x| *x += v[i] * dt);
        }
        let t3 = Instant::now();
        self.timing.integration_s += (t3 - t2).as_secs_f64();
        if explicit {
            self.drag_after_drift_explicit(scheme == DragScheme::Corrected, par);
        } else {
            self.end_solved_step(par);
        }
        let t4 = Instant::now();
        self.timing.lubrication_s += (t4 - t3).as_secs_f64();
        t4
    }

    /// v ← v + dt D/m, the explicit drag over the step, its dissipation booked exactly as the
    /// kick's: −dt D·(v + v′)/2.
    pub(super) fn apply_explicit_drag(&mut self, par: bool) {
        let dt = self.model.dt_s;
        let (d, inv_m) = (&self.drag_force, &self.inverse_mass);
        let v = &mut self.particles.velocity_m_s;
        self.dissipated_lubrication_j -= 0.5 * dt * kick_work(par, v, None, d, d, inv_m, dt);
    }
}
