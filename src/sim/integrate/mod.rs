//! Time integration: velocity Verlet for the explicit forces (Hertz, the dry-limit dashpot,
//! gravity, hooks such as capillary bridges) with the lubrication drag applied between the first
//! half kick and the drift: solved implicitly where it is stiff, explicitly where it is soft.
//!
//! [`Simulation::step`] is the pipeline, one call per phase:
//! 1. half kick   v ← v + (dt/2) F(x, v)/m (`kick.rs`);
//! 2. drag, before the drift: the step's drag by a two-stage L-stable SDIRK (`drag_stages.rs`,
//!    γ = 1 − 1/√2), each pair's coefficient c taken at the gap predicted for mid-step with the
//!    cut-off crossing located inside the step (`Law::step_coefficient`), by the scheme the last
//!    force pass chose (`drag_scheme.rs`): solved over all pairs (`solve.rs`: both stages
//!    (M + dt γC) y₁ = M v_a and (M + dt γC) y₂ = M y₁ by conjugate gradients with a 3×3
//!    block-Jacobi preconditioner, `sym3.rs`), each stage by fixed-point steps from per-pair
//!    predictors (`corrected_drag.rs`), or each pair alone in closed form (`explicit_drag.rs`).
//!    M + dt γC is symmetric positive definite for any μ ≥ 0 and dt > 0, so the solved drag never
//!    limits the time step. The drift velocity is v_b = γ y₁ + (1 − γ) y₂ and the step's end
//!    (1 + √2) y₂ − √2 y₁: per mode of load Z, v_b = (1 + γ²Z)/(1 + γZ)² v_a and the end
//!    (1 + (1 − √2)Z)/(1 + γZ)² v_a, second order, decaying as Z → ∞ (L-stable), and
//!    v_a − v = Z v_b exactly, so that every mode of a pressed drop creeps at F/c;
//! 3. drift       x ← x + dt v_b (`kick.rs`), then v ← the step's end. The step's impulse
//!    J = M (v_a − v) = dt C v_b is booked as dissipated at the drift's velocity, dt v_bᵀC v_b
//!    (each explicit scheme's as v_b·J), never negative;
//! 4. neighbours  rebuild the Verlet list if a particle moved more than skin/2, and the pair
//!    constants with it (`pair_cache.rs`);
//! 5. forces      F(x, v) with the new positions and the half-step velocities: the contacts, the
//!    wall and gravity (`contacts.rs`, or with the explicit drag in one pass, `explicit_drag.rs`),
//!    then the hooks; the pass also decides how the next step takes the drag;
//! 6. half kick   v ← v + (dt/2) F/m.
//!
//! With `numerics.drag_after_kick = false` the whole step's drag (backward Euler, no stages, no
//! located crossing) comes before step 1, and the explicit
//! schemes take the drag the force pass computed from its own velocities; the drift then moves
//! with a velocity the drag has not seen, and a pressed pair creeps (1 + load/2) times too fast
//! under the solve, (1 + load) under each pair's drag.
//!
//! The dry-limit dashpot's dissipated energy is the kinetic energy each kick removes through the
//! dashpot's share of F (exact for the scheme; see `kick.rs`), so the balance kinetic + elastic +
//! dissipated errs only by velocity Verlet's O(dt²) wander of the conservative part.
//!
//! **Pairs once, same bits on any thread count.** Pair forces, the preconditioner and the
//! solver's matrix–vector product walk the half neighbour list (each pair once, Newton's third
//! law). On one thread (or for small drops) a pass adds each pair's value to i and subtracts it
//! from j as it goes. On several, every pair pass cuts the rows into one block per thread; each
//! block first takes the pairs that cross into it from earlier blocks, then its own rows, so every
//! particle's sum is added in the serial order (`row_blocks.rs`, `solve_blocks.rs`): the same
//! bits as one thread. Every sum over particles is taken in fixed chunks added in order
//! (`sums.rs`, `part_sums.rs`). The passes run on the calling thread's team (`team.rs`), whose
//! workers spin between passes. Pair constants that depend only on the radii and masses are
//! cached per pair at each rebuild of the list; the radii and masses must not change after
//! [`Simulation::new`].

use crate::sim::effects::{dry_restitution, hertz, lubrication, ForceHook};
use crate::sim::neighbours::NeighbourList;
use crate::sim::numerics::Numerics;
use crate::sim::particles::Particles;
use crate::sim::team;
use nalgebra::Vector3;
use std::time::Instant;

type V3 = Vector3<f64>;

mod contacts;
mod corrected_drag;
mod drag_scheme;
mod drag_stages;
mod explicit_drag;
mod kick;
mod observables;
mod pair_cache;
mod part_sums;
mod row_blocks;
mod solve;
mod solve_blocks;
mod sums;
mod sym3;

pub use observables::Observables;

use drag_scheme::{DragScheme, LubState};
use pair_cache::{PairCache, WallConst};
use row_blocks::RowBlocks;
use solve::{CgRow, WarmChoice, WarmStart};

/// Fewer particles than this run every loop serially even on several threads: the team's
/// dispatch (a few µs a pass, about ten passes a step, `team.rs`), the crossing pairs that both
/// blocks compute (`row_blocks.rs`) and what a pass pays for inputs another core just wrote cost
/// more than a second thread saves. Both paths give the same bits; the measurements behind the
/// three thresholds are in `docs/performance.md`.
const PARALLEL_MIN_PARTICLES: usize = 4096;
/// The same with lubrication on, where a step's pair passes are most of it and threads pay
/// sooner.
const PARALLEL_MIN_PARTICLES_LUBRICATED: usize = 1024;
/// A step whose drag is solved runs threaded only from this many pairs in the neighbour list's
/// half (not particles: the solve's conjugate-gradient iterations have three passes over
/// particles to one over the pairs, and a 2D drop has about half the pairs per particle of a 3D
/// one).
const PARALLEL_MIN_PAIRS_SOLVED: usize = 12_000;

/// Lubrication parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct LubricationModel {
    /// The gap law (sphere, or cylinder for 2D discs).
    pub geometry: lubrication::Geometry,
    /// μ between particles (Pa·s).
    pub viscosity_pa_s: f64,
    /// β μ at the wall (Pa·s).
    pub wall_viscosity_pa_s: f64,
    /// R_l / r_p.
    pub roughness_ratio: f64,
    /// The numerical settings, as the scene resolved them: the cut-off
    /// ([`Numerics::lubrication_cutoff_over_radius`]), the solve's tolerance and iteration limit,
    /// the explicit schemes' limits ([`Numerics::explicit_drag_limit`],
    /// [`Numerics::corrected_drag_limit`]) and where the drag sits in the step
    /// ([`Numerics::drag_after_kick`]: between the first half kick and the drift, so that the
    /// drift moves with the dragged velocity, see `Simulation::step`). Each field's doc gives its
    /// meaning, default and range.
    pub numerics: Numerics,
}

/// The force model and numerics of a simulation; an effect that is off is `None` here.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// 2 or 3.
    pub dimensions: u32,
    /// Hertz contact modulus (Pa).
    pub youngs_modulus_pa: f64,
    /// The dry-limit dashpot's dimensionless damping γ (see `dry_restitution.rs`), if on.
    pub dry_damping: Option<f64>,
    /// Lubrication, if on.
    pub lubrication: Option<LubricationModel>,
    /// g (m/s²), if gravity is on.
    pub gravity_m_s2: Option<f64>,
    /// The time step (s).
    pub dt_s: f64,
    /// Verlet skin (m).
    pub skin_m: f64,
}

/// Where the time went.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Timing {
    /// Explicit forces (s).
    pub forces_s: f64,
    /// The implicit lubrication solve (s).
    pub lubrication_s: f64,
    /// Neighbour checks and rebuilds (s).
    pub neighbours_s: f64,
    /// Kicks and drifts (s).
    pub integration_s: f64,
    /// Observables, timeseries and snapshots (s).
    pub output_s: f64,
}

impl Timing {
    /// Total of the stages (s).
    pub fn total_s(&self) -> f64 {
        self.forces_s + self.lubrication_s + self.neighbours_s + self.integration_s + self.output_s
    }
}

/// Statistics of the implicit solver.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolverStats {
    /// Steps that ran a solve.
    pub solves: u64,
    /// Iterations in all.
    pub iterations: u64,
    /// The most iterations one step needed.
    pub max_iterations: u64,
    /// Steps that stopped at the iteration limit before the tolerance.
    pub unconverged: u64,
    /// Steps whose drag was explicit (no solve), by either scheme.
    pub explicit_steps: u64,
    /// Of those, the steps by the corrected scheme.
    #[serde(default)]
    pub corrected_steps: u64,
    /// The largest drag load dt·λ_max bound met by a force pass that computed it.
    pub largest_drag_load: f64,
}

/// A running simulation.
pub struct Simulation {
    /// The model.
    pub model: Model,
    /// The particles.
    pub particles: Particles,
    /// The Verlet list.
    pub neighbours: NeighbourList,
    /// Plug-in force laws.
    pub hooks: Vec<Box<dyn ForceHook>>,
    force: Vec<V3>,
    /// 1/m per particle (the kicks multiply: a division per particle was a third of a kick).
    inverse_mass: Vec<f64>,
    /// The dry-limit dashpot's share of `force` (the total minus the Hertz spring, the clamp
    /// included); empty when the dry limit is off.
    damping_force: Vec<V3>,
    pairs: PairCache,
    /// The rows cut into blocks for the threaded pair passes (`row_blocks.rs`).
    blocks: RowBlocks,
    wall: WallConst,
    lub: Option<LubState>,
    /// The explicit drag D of the last force pass (particles and wall; not part of `force`),
    /// used by the next step if it is explicit; empty when lubrication is off.
    drag_force: Vec<V3>,
    /// The per-pair drag after the drift, or the corrected scheme's predictor of the second stage
    /// (`drag_stages.rs`), of the last force pass; empty when
    /// lubrication is off, zero with the drag before the kick.
    drag_after_force: Vec<V3>,
    /// Per particle: Σ_j c_ij of the explicit pass, then its drag load (scratch).
    drag_load: Vec<f64>,
    /// How this step integrates the drag (decided by the last force pass).
    drag_step: DragScheme,
    /// The next explicit force pass computes the drag for the corrected scheme (the load of the
    /// plain coefficients, the pairs kept for the correction) instead of each pair's alone.
    corrected_pass: bool,
    /// The next force pass computes the explicit drag even after an implicit step (the last
    /// pass's per-pair drag was too stiff; the corrected one may not be).
    probe_next: bool,
    /// The step of the last solve (its preconditioner is stale after explicit steps).
    last_solve_step: Option<u64>,
    /// Force the parallel (Some(true)) or serial (Some(false)) passes (`force_parallel`).
    parallel_override: Option<bool>,
    /// Simulated time (s).
    pub time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Energy dissipated by the dry-limit dashpot (J).
    pub dissipated_dashpot_j: f64,
    /// Energy dissipated by lubrication (J).
    pub dissipated_lubrication_j: f64,
    /// Where the time went.
    pub timing: Timing,
    /// Implicit solver statistics.
    pub solver: SolverStats,
}

impl Simulation {
    /// Start a simulation: the neighbour list is built and the first forces computed.
    pub fn new(model: Model, particles: Particles, hooks: Vec<Box<dyn ForceHook>>) -> Self {
        let n = particles.len();
        let r_max = particles.radius_m.iter().cloned().fold(0.0, f64::max);
        let mut range = 0.0_f64;
        if let Some(l) = &model.lubrication {
            range = range.max(l.numerics.lubrication_cutoff_over_radius * r_max);
        }
        for h in &hooks {
            range = range.max(h.range_m());
        }
        let neighbours = NeighbourList::new(range, model.skin_m);
        let lub = model.lubrication.as_ref().map(|l| LubState {
            drag_velocity: vec![V3::zeros(); n],
            blocks: Vec::new(),
            wall_law: particles
                .radius_m
                .iter()
                .map(|&r| {
                    lubrication::Law::wall(
                        l.geometry,
                        l.wall_viscosity_pa_s,
                        r,
                        l.roughness_ratio,
                        l.numerics.lubrication_cutoff_over_radius,
                    )
                })
                .collect(),
            wall_c: vec![0.0; n],
            kicked: vec![V3::zeros(); n],
            solved_any: false,
            midpoint: vec![V3::zeros(); n],
            precond: vec![[0.0; 6]; n],
            rows: vec![CgRow::default(); n],
            warm: vec![WarmStart::default(); n],
            warm_choice: WarmChoice::default(),
            p: vec![V3::zeros(); n],
            q: vec![V3::zeros(); n],
        });
        let e = model.youngs_modulus_pa;
        let stiffness: Vec<f64> = particles.radius_m.iter().map(|&r| hertz::stiffness(e, r)).collect();
        let dashpot = match model.dry_damping {
            Some(gm) => stiffness
                .iter()
                .zip(&particles.mass_kg)
                .map(|(&k, &m)| dry_restitution::dashpot_prefactor(gm, m, k))
                .collect(),
            None => Vec::new(),
        };
        let inverse_mass = particles.mass_kg.iter().map(|m| 1.0 / m).collect();
        let damping_force = if model.dry_damping.is_some() { vec![V3::zeros(); n] } else { Vec::new() };
        let wet = model.lubrication.is_some();
        let (explicit_limit, corrected_limit) = model
            .lubrication
            .as_ref()
            .map_or((0.0, 0.0), |l| (l.numerics.explicit_drag_limit, l.numerics.corrected_drag_limit));
        let (drag_force, drag_load) =
            if wet { (vec![V3::zeros(); n], vec![0.0; n]) } else { (Vec::new(), Vec::new()) };
        let drag_after_force = drag_force.clone();
        let mut sim = Simulation {
            model,
            particles,
            neighbours,
            hooks,
            force: vec![V3::zeros(); n],
            inverse_mass,
            damping_force,
            pairs: PairCache::default(),
            blocks: RowBlocks::default(),
            wall: WallConst { stiffness, dashpot },
            lub,
            drag_force,
            drag_after_force,
            drag_load,
            // The first force pass may choose explicit drag at the full limit (each pair's
            // backward Euler first, unless only the corrected scheme is on).
            drag_step: if explicit_limit > 0.0 || corrected_limit > 0.0 {
                DragScheme::PerPair
            } else {
                DragScheme::Solved
            },
            corrected_pass: explicit_limit <= 0.0 && corrected_limit > 0.0,
            probe_next: false,
            last_solve_step: None,
            parallel_override: None,
            time_s: 0.0,
            steps: 0,
            dissipated_dashpot_j: 0.0,
            dissipated_lubrication_j: 0.0,
            timing: Timing::default(),
            solver: SolverStats::default(),
        };
        sim.update_neighbours();
        sim.drag_step = sim.compute_forces();
        sim
    }

    /// Total energy dissipated so far (J), the hooks' share (bridge formation) included.
    pub fn dissipated_j(&self) -> f64 {
        self.dissipated_dashpot_j + self.dissipated_lubrication_j + self.dissipated_hooks_j()
    }

    /// Energy the plug-in effects dissipated so far (J).
    pub fn dissipated_hooks_j(&self) -> f64 {
        self.hooks.iter().map(|h| h.dissipated_j()).sum()
    }

    /// The plug-in effects' timeseries columns (name with unit, value).
    pub fn hook_columns(&self) -> Vec<(String, f64)> {
        self.hooks.iter().flat_map(|h| h.columns(&self.particles)).collect()
    }

    /// Run the parallel passes (true) or the serial ones (false) whatever the drop's size, or
    /// choose by size again (None): for benchmarks of the threaded path on drops below
    /// `PARALLEL_MIN_PARTICLES` (4,096; `PARALLEL_MIN_PARTICLES_LUBRICATED`, 1,024, with
    /// lubrication on). Both give the same bits. The parallel passes use the calling thread's
    /// team (`sim::team::install`); without one they run their parts in turn.
    pub fn force_parallel(&mut self, parallel: Option<bool>) {
        self.parallel_override = parallel;
    }

    /// Whether this step's loops run in parallel: on more than one thread of the calling
    /// thread's team (`team.rs`), for drops of at least `PARALLEL_MIN_PARTICLES`
    /// (`PARALLEL_MIN_PARTICLES_LUBRICATED` with lubrication on), or with at least
    /// `PARALLEL_MIN_PAIRS_SOLVED` pairs when this step solves the drag.
    fn parallel(&self) -> bool {
        self.parallel_override.unwrap_or_else(|| {
            let large = match (&self.lub, self.drag_step) {
                (None, _) => self.particles.len() >= PARALLEL_MIN_PARTICLES,
                (Some(_), DragScheme::Solved) => self.neighbours.pairs() >= PARALLEL_MIN_PAIRS_SOLVED,
                (Some(_), _) => self.particles.len() >= PARALLEL_MIN_PARTICLES_LUBRICATED,
            };
            large && team::threads() > 1
        })
    }

    /// Advance one step (the phases of the module doc).
    pub fn step(&mut self) {
        let dt = self.model.dt_s;
        let par = self.parallel();
        let scheme = self.drag_step;
        let start = Instant::now();
        // 1–3: the half kick, the drag and the drift (with the drag before the kick: the drag,
        // the half kick and the drift).
        let drifted = if self.lub.is_some() && self.drag_after_kick() {
            self.kick_drag_drift(scheme, par, start)
        } else {
            self.drag_kick_drift(scheme, par, start)
        };
        // 4: the neighbour list.
        self.update_neighbours();
        let listed = Instant::now();
        self.timing.neighbours_s += (listed - drifted).as_secs_f64();
        // 5: the forces, and how the next step takes the drag.
        let next_scheme = self.compute_forces();
        let forced = Instant::now();
        self.timing.forces_s += (forced - listed).as_secs_f64();
        // 6: the second half kick.
        self.kick(0.5 * dt, None, par);
        self.timing.integration_s += forced.elapsed().as_secs_f64();
        self.count_drag_step(scheme);
        self.drag_step = next_scheme;
        self.time_s += dt;
        self.steps += 1;
    }

    /// The forces of step 5: the pairs', the wall's and gravity's (`drag_scheme.rs`, which also
    /// returns how the next step takes the drag), then the hooks'.
    fn compute_forces(&mut self) -> DragScheme {
        let next = self.pair_forces();
        let Simulation { particles, neighbours, force, hooks, steps, .. } = self;
        for h in hooks.iter_mut() {
            h.prepare(particles, neighbours, *steps);
        }
        for h in hooks.iter() {
            h.add_forces(particles, neighbours, force);
        }
        next
    }

    fn update_neighbours(&mut self) {
        self.neighbours.parallel = self.parallel();
        if self.neighbours.needs_rebuild(&self.particles.position_m) {
            self.neighbours.build(
                &self.particles.position_m,
                &self.particles.radius_m,
                self.model.dimensions == 2,
            );
        }
        if self.pairs.build != self.neighbours.builds {
            self.cache_pairs();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A jittered cubic lattice of `side`³ particles, some overlapping, falling on the wall.
    fn block(side: usize, seed: u64) -> Particles {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let r = 138e-6;
        let mut p = Particles::default();
        for a in 0..side {
            for b in 0..side {
                for c in 0..side {
                    let jitter = V3::new(rng.random(), rng.random(), rng.random()) * 0.1 * r;
                    let x = V3::new(a as f64, b as f64, c as f64) * 2.02 * r + jitter + V3::z() * 1.01 * r;
                    let v = V3::new(rng.random(), rng.random(), rng.random()) * 0.2 - V3::z();
                    let rad = r * rng.random_range(0.95..1.05);
                    p.push(x, v, rad, crate::physics::sphere_mass_kg(rad, 3840.0));
                }
            }
        }
        p
    }

    /// `limits`: the per-pair and corrected limits of the explicit drag.
    fn run(
        parallel: bool,
        dry: bool,
        (explicit_limit, corrected_limit): (f64, f64),
    ) -> (Vec<u64>, SolverStats) {
        let p = block(9, 5);
        let model = Model {
            dimensions: 3,
            youngs_modulus_pa: 50e6,
            dry_damping: dry.then_some(0.1),
            lubrication: (!dry).then_some(LubricationModel {
                geometry: lubrication::Geometry::Sphere,
                viscosity_pa_s: 0.1,
                wall_viscosity_pa_s: 0.05,
                roughness_ratio: 0.01,
                numerics: Numerics {
                    solver_tolerance: 1e-10,
                    solver_max_iterations: 100,
                    explicit_drag_limit: explicit_limit,
                    corrected_drag_limit: corrected_limit,
                    ..Numerics::default()
                },
            }),
            gravity_m_s2: Some(9.81),
            dt_s: 5e-8,
            skin_m: 0.2 * 138e-6,
        };
        team::install(2, || {
            let mut sim = Simulation::new(model, p, Vec::new());
            sim.parallel_override = Some(parallel);
            for _ in 0..300 {
                sim.step();
            }
            let mut bits = vec![sim.dissipated_j().to_bits()];
            for (x, v) in sim.particles.position_m.iter().zip(&sim.particles.velocity_m_s) {
                bits.extend(x.iter().chain(v.iter()).map(|c| c.to_bits()));
            }
            (bits, sim.solver.clone())
        })
        .0
    }

    /// The serial scatter and the parallel gather sum every pair in the same order.
    #[test]
    fn serial_and_parallel_passes_give_the_same_bits() {
        let cases = [
            (true, (1.0, 0.0)),
            (false, (0.0, 0.0)),
            (false, (1.0, 0.0)),
            (false, (0.0, 2.0)),
            (false, (0.05, 1.0)),
        ];
        for (dry, limits) in cases {
            let (a, sa) = run(false, dry, limits);
            let (b, _) = run(true, dry, limits);
            assert!(a == b, "serial and parallel differ (dry: {dry}, explicit limits {limits:?})");
            if !dry && limits == (0.0, 0.0) {
                assert!(sa.iterations > 0 && sa.explicit_steps == 0, "{sa:?}");
            }
            if !dry && limits.0 > 0.0 {
                assert!(sa.explicit_steps > 0, "{sa:?}");
            }
            if !dry && limits.1 > limits.0 {
                assert!(sa.corrected_steps > 0, "{sa:?}");
            }
            if !dry && limits.1 <= limits.0 {
                assert_eq!(sa.corrected_steps, 0, "{sa:?}");
            }
        }
    }
}
