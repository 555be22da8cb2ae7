//! Time integration: velocity Verlet for the explicit forces (Hertz, the dry-limit dashpot,
//! gravity, hooks such as capillary bridges) with the lubrication drag applied at the start of
//! each step: solved implicitly where it is stiff, explicitly where it is soft.
//!
//! One step of length dt (with `LubricationModel::drag_after_kick`, the default):
//! 1. half kick   v ← v + (dt/2) F(x, v)/m
//! 2. lubrication v ← the solution of (M + dt C(x + (dt/2) v)) v′ = M v (backward Euler on the
//!    drag alone, its coefficients at the positions predicted for mid-step),
//!    with C the dashpot matrix of every lubricated pair and the wall; solved by conjugate
//!    gradients with a 3×3 block-Jacobi preconditioner (rebuilt every
//!    `PRECONDITIONER_REFRESH_SOLVES` solves), warm-started from the last step's correction, to
//!    a relative residual `numerics.solver_tolerance`. M + dt C is symmetric positive definite
//!    for any μ ≥ 0 and dt > 0, and the kinetic energy can only fall
//!    (v′ᵀMv′ ≤ v′ᵀMv ≤ |v′|_M |v|_M), so the drag never limits the time step: it is
//!    unconditionally stable from μ = 0 to 10 Pa·s and beyond. Its time constant m*/c may be a
//!    hundred times shorter than dt; backward Euler then damps the relative velocity as the
//!    physical drag would (to 1/(1 + dt c/m*) instead of e^{−dt c/m*} per step). Taken after
//!    the kick, the drift moves with the dragged velocity: a pressed pair creeps at F/c (see
//!    `step` for the energy booking this needs).
//!    Or, when the last force pass found the drag soft (its load within
//!    `LubricationModel::explicit_limit`), v + dt D/m with D the drag that pass computed: each
//!    pair's backward Euler as if the pair were alone, at the velocities the kick of its forces
//!    predicted, with no solve; or, up to
//!    `LubricationModel::corrected_limit`, that as a predictor and then two fixed-point steps
//!    v″ = v − dt M⁻¹C v′ of the coupled backward Euler (the corrected scheme; see
//!    `explicit_drag.rs`).
//! 3. drift       x ← x + dt v
//! 4. neighbours  rebuild the Verlet list if a particle moved more than skin/2
//! 5. forces      F(x, v) with the new positions and the half-step velocities (the dashpot);
//!    with the drag explicit (or every `PROBE_INTERVAL_STEPS` steps when it is solved) the same
//!    pass computes the next step's D (and for the corrected scheme keeps the lubricated pairs'
//!    weights) and its load, and decides whether that step solves
//! 6. half kick   v ← v + (dt/2) F/m
//!
//! With `drag_after_kick = false` (the order until session 11) step 2 comes before step 1, and
//! the explicit schemes take the drag the force pass computed from its velocities; the drift
//! then moves with a velocity the drag has not seen, and a pressed pair creeps (1 + load/2)
//! times too fast under the solve, (1 + load) under each pair's drag.
//!
//! The dry-limit dashpot's dissipated energy is the kinetic energy each kick removes through the
//! dashpot's share of F (exact for the scheme; see `kick`), so the balance kinetic + elastic +
//! dissipated errs only by velocity Verlet's O(dt²) wander of the conservative part.
//!

//! **Pairs once, same bits on any thread count.** Pair forces, the preconditioner and the
//! solver's matrix–vector product walk the half neighbour list (each pair once, Newton's third
//! law). On one thread (or for small drops) a pass adds each pair's value to i and subtracts it
//! from j as it goes. On several, every pair pass (the forces, the corrected drag's fixed-point
//! steps, the solve's set-up and product) cuts the rows into one block per thread; each block
//! first takes the pairs that cross into it from earlier blocks, then its own rows, so every
//! particle's sum is added in the serial order (`row_blocks.rs`, `solve_blocks.rs`): the same
//! bits as one thread. Every sum over particles is taken in fixed chunks added in order, on
//! several threads one part per thread with each chunk's terms still added in index order
//! (`part_sums.rs`; the kicks' dashpot work by whole chunks, see `kick_work`). The passes run on the calling thread's team (`team.rs`), whose
//! workers spin between passes. Pair constants that depend only on the radii and masses (the
//! contact stiffness, the dashpot prefactor, the lubrication law) are cached per pair at each
//! rebuild of the list; the radii and masses must not change after [`Simulation::new`].

use crate::sim::effects::{dry_restitution, gravity, hertz, lubrication, ForceHook};
use crate::sim::neighbours::NeighbourList;
use crate::sim::particles::Particles;
use crate::sim::team;
use nalgebra::Vector3;
use std::time::Instant;

type V3 = Vector3<f64>;

mod explicit_drag;
mod part_sums;
mod row_blocks;
mod solve_blocks;

use part_sums::PartSums;
use row_blocks::RowBlocks;

/// Parallel tasks work on at least this many particles (or list rows).
const MIN_LEN: usize = 256;
/// Sums over particles are taken in chunks of this size, then added in order.
const SUM_CHUNK: usize = 1024;
/// Fewer particles than this run every loop serially even on several threads: the team's
/// dispatch (a few µs a pass, about ten passes a step, `team.rs`), the crossing pairs that
/// both blocks compute (`row_blocks.rs`) and, most of all on this VM, what a pass pays for
/// inputs the other core just wrote (likely their cache lines moving: a serial kick after a
/// threaded force pass took 17 µs instead of 5 at 2,873 particles, however the kick was split)
/// cost more than a second thread saves. Both paths give the same bits. Measured (session 14, `simulate data/scenes/dry-3d.toml --set
/// run.snapshot_interval_t0=0 --threads 1|2`, two alternations, particle-steps/s, one thread
/// against two): 2,873 particles over 6 t₀ 2.26–2.30e7 against 1.97–2.26e7 (over 20 t₀, 0.97 s
/// against 1.34 s); 5,136 (`drop.diameter_m=5.7e-3`) 1.91–1.93e7 against 2.56–2.60e7; 9,498
/// (`7e-3`, 1 t₀) 1.42–1.46e7 against 2.05–2.18e7. (With rayon's pool, whose idle worker slept
/// between passes, two threads lost below 8,192 dry and 32,768 wet particles.)
const PARALLEL_MIN_PARTICLES: usize = 4096;
/// The same with lubrication on, where a step's pair passes are most of it and threads pay
/// sooner: `wet-3d` over 6 t₀ at 1,191 particles (`drop.diameter_m=3.5e-3`) 7.74–7.79e6
/// against 9.65–9.92e6, at 2,873 (`cargo bench --bench sim -- --quick nomatch`, fastest /
/// median of 7 rounds) 7.10e6 / 6.96e6 against 1.17e7 / 1.13e7.
const PARALLEL_MIN_PARTICLES_LUBRICATED: usize = 1024;
/// A step whose drag is solved runs threaded only from this many pairs in the neighbour list's
/// half (not particles: the solve's conjugate-gradient iterations have three passes over
/// particles to one over the pairs, and a 2D drop has about half the pairs per particle of a 3D
/// one). Both paths give the same bits. Measured (session 15, `simulate
/// data/scenes/wet-3d.toml --set numerics.corrected_drag_limit=0 --set
/// numerics.explicit_drag_limit=0` and `data/scenes/bounce-2d.toml`, solved every step, two
/// alternations, particle-steps/s, one thread against two): 3D, 1,191 particles (6,641 pairs)
/// 6.51–6.66e6 against 6.41–6.58e6; 1,906 (10,846) 6.13–6.27e6 against 6.85–8.14e6; 2D, 1,267
/// discs (3,579) 5.91e6 against 3.73e6; 3,020 (8,603) 5.03–5.08e6 against 5.09–5.17e6; 6,029
/// (17,296) 4.71–4.73e6 against 8.26–8.50e6.
const PARALLEL_MIN_PAIRS_SOLVED: usize = 12_000;
/// The lubrication solve rebuilds its block-Jacobi preconditioner every this many solves and
/// reuses it between: any symmetric positive definite preconditioner leaves the solution as it
/// is (only the iteration count can change), and its set-up was a third of the solve's pair
/// work. The drag of a pair changes by at most ~20 % a step (its gap against R_l at 1 m/s).
const PRECONDITIONER_REFRESH_SOLVES: u64 = 8;
/// After an implicit step the force pass computes the explicit drag, to see whether the next
/// step may use it, only every this many steps: the pass costs about as much as a solve, so a
/// stiff run pays about 1/64 of one per step for the chance to turn explicit.
const PROBE_INTERVAL_STEPS: u64 = 64;
/// After an implicit step the drag turns explicit only at this fraction of the limit.
const RETURN_FRACTION: f64 = 0.8;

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
    /// h_c / r_p.
    pub cutoff_ratio: f64,
    /// Relative residual to reach.
    pub tolerance: f64,
    /// Most iterations per step.
    pub max_iterations: usize,
    /// The drag is integrated explicitly, in the force pass, while its load (the Gershgorin
    /// bound dt·λ_max of M⁻¹C, see `explicit_drag.rs`) stays at or below this; above it, and
    /// always when 0, it is solved implicitly. At most 1: the drag may then stop a relative
    /// velocity within a step but never reverse it.
    pub explicit_limit: f64,
    /// Above `explicit_limit` and up to this load the drag is still explicit, by the corrected
    /// scheme (each pair's drag as a predictor, then fixed-point steps of the coupled backward
    /// Euler over the same pairs: two after the kick, one before; see `explicit_drag.rs`), and
    /// solved only above it. At most 2
    /// (the load bounds the spectral radius of dt M⁻¹C); at or below `explicit_limit` it is off.
    pub corrected_limit: f64,
    /// Every step takes the drag between the first half kick and the drift (kick, drag, drift,
    /// kick) instead of before the kick, so that the drift moves with the dragged velocity:
    /// under a stiff drag a pressed pair then creeps at F/c, where the drag before the kick let
    /// it drift at F/c + (dt/2) F/m*, (1 + dt c/2m*) times too fast (see `Simulation::step`).
    /// The explicit schemes then apply the drag the force pass computed at the velocities the
    /// kick of the last forces predicts; before the kick, at the force pass's own velocities.
    pub drag_after_kick: bool,
}

/// How a step integrates the lubrication drag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DragScheme {
    /// Backward Euler, solved over all pairs (or no lubrication at all).
    Solved,
    /// The explicit drag of the last force pass, each pair's backward Euler as if alone.
    PerPair,
    /// The explicit drag of the last force pass as a predictor, corrected by fixed-point steps of
    /// the coupled backward Euler (two after the kick, one before).
    Corrected,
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

/// A symmetric 3×3 matrix as (xx, yy, zz, xy, xz, yz).
type Sym = [f64; 6];

#[inline(always)]
fn sym_add(a: &mut Sym, b: &Sym) {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
}

/// s n nᵀ.
#[inline(always)]
fn sym_outer(n: &V3, s: f64) -> Sym {
    [n.x * n.x * s, n.y * n.y * s, n.z * n.z * s, n.x * n.y * s, n.x * n.z * s, n.y * n.z * s]
}

/// The inverse of a symmetric positive definite matrix (cofactors over the determinant), or
/// `fallback()` if it is singular (a closure: the fallback's divisions were a third of the
/// preconditioner's cost when computed for every particle).
#[inline]
fn sym_inverse(m: &Sym, fallback: impl FnOnce() -> Sym) -> Sym {
    let [xx, yy, zz, xy, xz, yz] = *m;
    let a = yy * zz - yz * yz;
    let b = xz * yz - xy * zz;
    let c = xy * yz - xz * yy;
    let det = xx * a + xy * b + xz * c;
    if !(det.is_finite() && det > 0.0) {
        return fallback();
    }
    let inv = 1.0 / det;
    let d = xx * zz - xz * xz;
    let e = xy * xz - xx * yz;
    let f = xx * yy - xy * xy;
    [a * inv, d * inv, f * inv, b * inv, c * inv, e * inv]
}

#[inline(always)]
fn sym_mul(m: &Sym, r: &V3) -> V3 {
    V3::new(
        m[0] * r.x + m[3] * r.y + m[4] * r.z,
        m[3] * r.x + m[1] * r.y + m[5] * r.z,
        m[4] * r.x + m[5] * r.y + m[2] * r.z,
    )
}

/// The constants of one pair that the force pass reads, packed in one record so that the pass
/// streams a single array (it was four: the partner, r_i + r_j, K and the dashpot prefactor).
#[derive(Debug, Clone, Copy, Default)]
struct ContactConst {
    /// The partner j > i (a copy of `half_index[k]`, k the pair's number).
    j: u32,
    /// r_i + r_j.
    sum_radius_m: f64,
    /// Hertz stiffness K.
    stiffness: f64,
    /// The dashpot prefactor γ √(m* K) (0 when the dry limit is off).
    dashpot: f64,
}

/// Per-pair constants for the current neighbour list (indexed like `half_index`).
#[derive(Default)]
struct PairCache {
    /// The list build these belong to (0: none yet).
    build: u64,
    /// The contact constants of the pairs that can touch before the next rebuild, in list
    /// order, rows at `contact_start[i]..contact_start[i + 1]`: those whose gap at the build was
    /// below the skin (every particle moves less than skin/2 before the list is rebuilt, so a
    /// gap closes by less than the skin). With lubrication on, the list reaches further and
    /// most of its pairs cannot touch; the force pass skips them.
    contact: Vec<ContactConst>,
    contact_start: Vec<u32>,
    /// The lubrication constants of each pair (empty when lubrication is off), and the explicit
    /// pass's other constants.
    lubrication: Vec<LubConst>,
    explicit: Vec<ExplicitConst>,
}

/// Per-particle constants of the wall contact (the radii and masses are fixed).
struct WallConst {
    /// Hertz stiffness K of particle i on the wall.
    stiffness: Vec<f64>,
    /// The wall dashpot's prefactor γ √(m_i K) (empty when the dry limit is off).
    dashpot: Vec<f64>,
}

/// The lubrication constants of one pair of the list.
#[derive(Debug, Clone, Copy)]
struct LubConst {
    law: lubrication::Law,
    /// r_i + r_j.
    sum_radius_m: f64,
    /// (r_i + r_j + the cut-off gap)²: beyond this squared distance the pair has no drag, found
    /// without a square root (most pairs of the list are).
    reach2_m2: f64,
}

/// What the explicit pass reads of a pair besides its `LubConst` (apart, so that the solve's
/// pair pass streams only what it reads).
#[derive(Debug, Clone, Copy)]
struct ExplicitConst {
    /// Hertz stiffness K.
    stiffness: f64,
    /// The dry-limit dashpot prefactor γ √(m* K) (0 when the dry limit is off).
    dashpot: f64,
    /// dt/m*: the step over the pair's reduced mass.
    step_over_reduced_mass: f64,
}

/// A lubricated pair this step (c > 0), for the serial passes. Its dashpot c n nᵀ is stored as
/// w d dᵀ (w = c/|d|²), which needs no unit vector.
#[derive(Debug, Clone, Copy)]
struct LubPair {
    /// The partner j > i.
    j: u32,
    /// w = c/|d|².
    w: f64,
    /// x_i − x_j at mid-step.
    d: V3,
}

/// A particle's vectors of the conjugate-gradient solve, side by side (each pass over particles
/// reads and writes several of them).
#[derive(Debug, Clone, Copy, Default)]
struct CgRow {
    /// The right-hand side M v.
    b: V3,
    /// The iterate.
    x: V3,
    /// The residual b − A x.
    r: V3,
    /// The preconditioned residual.
    z: V3,
    /// The solve's correction v′ − v, kept as the next step's starting guess.
    correction: V3,
}

struct LubState {
    /// The velocities the explicit pass takes the drag at (after the kick: v + dt F/m).
    drag_velocity: Vec<V3>,
    /// The explicit pass's or the solve's blocks of rows (one when serial), with the pairs the
    /// corrected scheme or the solve keeps (the last pass's: a step either solves or not).
    blocks: Vec<explicit_drag::ExplicitBlock>,
    /// Per particle: the wall's law and its coefficient this step.
    wall_law: Vec<lubrication::Law>,
    wall_c: Vec<f64>,
    /// Positions predicted for mid-step.
    midpoint: Vec<V3>,
    /// The block-Jacobi preconditioner (accumulated, then inverted in place).
    precond: Vec<Sym>,
    /// CG vectors: those of each particle together, then the search direction and A p.
    rows: Vec<CgRow>,
    p: Vec<V3>,
    q: Vec<V3>,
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

/// v ← v + h f/m with Σ part·(v + v′), chunked as [`sum`] (zipped slices, so that the loop
/// reads no bounds or captures); with `drift` = (x, dt), also x ← x + dt v′ in the same pass
/// (the kick before the drift: one pass over the velocities instead of two).
fn kick_work(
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
    // a 5,136-particle dry drop's step (6 chunks) ran 20 % slower with its kicks cut in halves,
    // though those balance better (`docs/performance-log.md`, session 15).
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

/// `f(i, &mut out[i])` for every i, in parallel or not.
#[inline]
fn each<T: Send>(par: bool, out: &mut [T], f: impl Fn(usize, &mut T) + Sync + Send) {
    if par {
        team::for_each_part(team::split_aligned(out, MIN_LEN), |(start, part)| {
            part.iter_mut().enumerate().for_each(|(m, o)| f(start + m, o))
        });
    } else {
        out.iter_mut().enumerate().for_each(|(i, o)| f(i, o));
    }
}

/// [`each`] over two slices of the same length, `f(i, &mut a[i], &mut b[i])`.
#[inline]
fn each2<T: Send, U: Send>(
    par: bool,
    a: &mut [T],
    b: &mut [U],
    f: impl Fn(usize, &mut T, &mut U) + Sync + Send,
) {
    if par {
        let parts =
            team::split_aligned(a, MIN_LEN).into_iter().zip(team::split_aligned(b, MIN_LEN)).collect();
        team::for_each_part(parts, |((start, pa), (_, pb))| {
            pa.iter_mut().zip(pb).enumerate().for_each(|(m, (x, y))| f(start + m, x, y))
        });
    } else {
        a.iter_mut().zip(b.iter_mut()).enumerate().for_each(|(i, (x, y))| f(i, x, y));
    }
}

/// Σ f(i) over 0..n in chunks of `SUM_CHUNK` added in order: the same bits in parallel (one
/// part per thread, `part_sums.rs`) or not.
#[inline]
fn sum(par: bool, n: usize, f: impl Fn(usize) -> f64 + Sync + Send) -> f64 {
    let chunk = |c: usize| -> f64 {
        let mut s = 0.0;
        for i in c * SUM_CHUNK..((c + 1) * SUM_CHUNK).min(n) {
            s += f(i);
        }
        s
    };
    let chunks = n.div_ceil(SUM_CHUNK);
    if par {
        let parts = team::aligned_ranges(n, MIN_LEN);
        part_sums::total(team::for_each_part(parts, |r| {
            PartSums::fold(r.start, r.len(), |m| [f(r.start + m)])
        }))[0]
    } else {
        (0..chunks).map(chunk).fold(0.0, |a, b| a + b)
    }
}

/// Two sums of `f(i, &mut out[i])` over every i, chunked as [`sum`] (each the bits that `sum`
/// would give it alone).
#[inline]
fn sum2_each<T: Send>(
    par: bool,
    out: &mut [T],
    f: impl Fn(usize, &mut T) -> (f64, f64) + Sync + Send,
) -> (f64, f64) {
    let chunk = |(c, part): (usize, &mut [T])| -> (f64, f64) {
        let (mut s, mut t) = (0.0, 0.0);
        for (m, o) in part.iter_mut().enumerate() {
            let (a, b) = f(c * SUM_CHUNK + m, o);
            s += a;
            t += b;
        }
        (s, t)
    };
    if par {
        let [s, t] =
            part_sums::total(team::for_each_part(team::split_aligned(out, MIN_LEN), |(start, part)| {
                PartSums::fold(start, part.len(), |m| {
                    let (a, b) = f(start + m, &mut part[m]);
                    [a, b]
                })
            }));
        return (s, t);
    }
    let parts: Vec<(f64, f64)> = out.chunks_mut(SUM_CHUNK).enumerate().map(chunk).collect();
    parts.iter().fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d))
}

/// [`sum2_each`] over two slices of the same length, `f(i, &mut a[i], &mut b[i])`.
#[inline]
fn sum2_each2<T: Send, U: Send>(
    par: bool,
    a: &mut [T],
    b: &mut [U],
    f: impl Fn(usize, &mut T, &mut U) -> (f64, f64) + Sync + Send,
) -> (f64, f64) {
    // A slice of `()` takes no memory.
    sum2_each3(par, a, b, &mut vec![(); a.len()], |i, x, y, _| f(i, x, y))
}

/// [`sum2_each`] over three slices of the same length, `f(i, &mut a[i], &mut b[i], &mut c[i])`.
#[inline]
fn sum2_each3<T: Send, U: Send, W: Send>(
    par: bool,
    a: &mut [T],
    b: &mut [U],
    c: &mut [W],
    f: impl Fn(usize, &mut T, &mut U, &mut W) -> (f64, f64) + Sync + Send,
) -> (f64, f64) {
    type Parts<'a, T, U, W> = ((&'a mut [T], &'a mut [U]), &'a mut [W]);
    let chunk = |(k, ((pa, pb), pc)): (usize, Parts<T, U, W>)| -> (f64, f64) {
        let (mut s, mut t) = (0.0, 0.0);
        for (m, ((x, y), z)) in pa.iter_mut().zip(pb.iter_mut()).zip(pc.iter_mut()).enumerate() {
            let (u, w) = f(k * SUM_CHUNK + m, x, y, z);
            s += u;
            t += w;
        }
        (s, t)
    };
    if par {
        let parts = team::split_aligned(a, MIN_LEN)
            .into_iter()
            .zip(team::split_aligned(b, MIN_LEN))
            .zip(team::split_aligned(c, MIN_LEN))
            .collect();
        let [s, t] = part_sums::total(team::for_each_part(parts, |(((start, pa), (_, pb)), (_, pc))| {
            PartSums::fold(start, pa.len(), |m| {
                let (u, w) = f(start + m, &mut pa[m], &mut pb[m], &mut pc[m]);
                [u, w]
            })
        }));
        return (s, t);
    }
    let parts: Vec<(f64, f64)> = a
        .chunks_mut(SUM_CHUNK)
        .zip(b.chunks_mut(SUM_CHUNK))
        .zip(c.chunks_mut(SUM_CHUNK))
        .enumerate()
        .map(chunk)
        .collect();
    parts.iter().fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d))
}

fn dot(par: bool, a: &[V3], b: &[V3]) -> f64 {
    sum(par, a.len(), |i| a[i].dot(&b[i]))
}

/// The normal force of a particle pair (on i, along d = x_i − x_j) and its dashpot's share
/// (with the dry-limit dashpot if `DAMPED`, else zero), or `None` beyond contact. The velocities
/// are read only when damped.
#[inline(always)]
fn contact<const DAMPED: bool>(xi: &V3, vi: &V3, xj: &V3, vj: &V3, c: &ContactConst) -> Option<(V3, V3)> {
    let d = xi - xj;
    let dist2 = d.norm_squared();
    let sum_radius = c.sum_radius_m;
    if dist2 >= sum_radius * sum_radius {
        return None;
    }
    Some(touching_force::<DAMPED>(d, dist2, vi - vj, sum_radius, c.stiffness, c.dashpot))
}

/// The normal force on i of a touching pair (`dist2` = |d|² < `sum_radius`², d = x_i − x_j,
/// `dv` = v_i − v_j, read only when damped) and its dashpot's share.
#[inline(always)]
fn touching_force<const DAMPED: bool>(
    d: V3,
    dist2: f64,
    dv: V3,
    sum_radius: f64,
    stiffness: f64,
    dashpot: f64,
) -> (V3, V3) {
    let dist = dist2.sqrt();
    let overlap = sum_radius - dist;
    let inv = 1.0 / dist;
    let fe = hertz::force(stiffness, overlap);
    if DAMPED {
        let u = dv.dot(&d) * inv;
        let fnorm = (fe - dry_restitution::dashpot_at(dashpot, overlap) * u).max(0.0);
        (d * (fnorm * inv), d * ((fnorm - fe) * inv))
    } else {
        (d * (fe * inv), V3::zeros())
    }
}

/// The wall's normal force on a particle (z) and its dashpot's share (zero if undamped), from the
/// particle's wall stiffness and (if damped) its wall dashpot prefactor γ √(m K).
#[inline(always)]
fn wall_contact(k: f64, eta: Option<f64>, radius: f64, z: f64, vz: f64) -> (f64, f64) {
    let gap = z - radius;
    if gap >= 0.0 {
        return (0.0, 0.0);
    }
    let overlap = -gap;
    let fe = hertz::force(k, overlap);
    match eta {
        Some(eta) => {
            let fnorm = (fe - dry_restitution::dashpot_at(eta, overlap) * vz).max(0.0);
            (fnorm, fnorm - fe)
        }
        None => (fe, 0.0),
    }
}

/// The wall's normal force on a particle plus its weight with gravity `g` on (z), and the wall
/// dashpot's share ([`wall_contact`]'s arguments, and the particle's mass).
#[inline(always)]
fn wall_and_weight(
    k: f64,
    eta: Option<f64>,
    radius: f64,
    z: f64,
    vz: f64,
    mass: f64,
    g: Option<f64>,
) -> (f64, f64) {
    let (mut fz, fdz) = wall_contact(k, eta, radius, z, vz);
    if let Some(g) = g {
        fz += gravity::force_z(mass, g);
    }
    (fz, fdz)
}

/// The pair pass over the contact rows `rows` (`row_start`, see `PairCache::contact`): each
/// pair once, its force (and if `DAMPED` its dashpot's share, into `damping`) added to i and
/// subtracted from j as it goes, into `force` and `damping` indexed from `rows.start`. A
/// partner beyond them is left alone: a block of a threaded pass (`row_blocks.rs`) has it from
/// the crossing pairs' pass. Zero-force pairs are skipped: adding them changed nothing (no sum
/// here can be −0), so the bits are those of the full sum.
/// (Finding a row's touching pairs first without a branch, as the explicit drag's pass does, was
/// tried: 7 % faster on the falling drop, 20 % slower once it spreads, where most pairs touch.)
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair_rows<const DAMPED: bool, const BLOCKED: bool>(
    x: &[V3],
    v: &[V3],
    rows: std::ops::Range<usize>,
    row_start: &[u32],
    consts: &[ContactConst],
    force: &mut [V3],
    damping: &mut [V3],
) {
    // Serially (one block from row 0) the offsets vanish at compile time.
    let lo = if BLOCKED { rows.start } else { 0 };
    for i in rows {
        let (xi, vi) = (x[i], v[i]);
        let mut fi = force[i - lo];
        let mut di = if DAMPED { damping[i - lo] } else { V3::zeros() };
        for c in &consts[row_start[i] as usize..row_start[i + 1] as usize] {
            let j = c.j as usize;
            if let Some((f, fd)) = contact::<DAMPED>(&xi, &vi, &x[j], &v[j], c) {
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
        }
        force[i - lo] = fi;
        if DAMPED {
            damping[i - lo] = di;
        }
    }
}

/// What the contact pairs that cross into a block from earlier ones (`crossing`: row, index into
/// `consts`, in row order) subtract from their partners, into the block's `force` and `damping`
/// indexed from `lo`: the start of its threaded pass (`row_blocks.rs`).
#[allow(clippy::too_many_arguments)]
fn crossing_contacts<const DAMPED: bool>(
    x: &[V3],
    v: &[V3],
    crossing: &[(u32, u32)],
    consts: &[ContactConst],
    lo: usize,
    force: &mut [V3],
    damping: &mut [V3],
) {
    for &(i, e) in crossing {
        let (i, c) = (i as usize, &consts[e as usize]);
        let j = c.j as usize;
        if let Some((f, fd)) = contact::<DAMPED>(&x[i], &v[i], &x[j], &v[j], c) {
            force[j - lo] -= f;
            if DAMPED {
                damping[j - lo] -= fd;
            }
        }
    }
}

/// The serial pass of the wall and gravity: each particle's [`wall_and_weight`] added to its
/// pair sum (and if `DAMPED` the dashpot's share to its damping). A loop over zipped slices of
/// its own: as a closure called per particle, it was not inlined and checked bounds for each
/// (0.49 s of `dry-3d`'s 40 t₀).
fn serial_wall_pass<const DAMPED: bool>(
    (x, v, rad, mass): (&[V3], &[V3], &[f64], &[f64]),
    g: Option<f64>,
    (stiffness, dashpot): (&[f64], &[f64]),
    force: &mut [V3],
    damping: &mut [V3],
) {
    let particles = x.iter().zip(v).zip(rad).zip(mass);
    if DAMPED {
        let walls = stiffness.iter().zip(dashpot);
        let outs = force.iter_mut().zip(damping.iter_mut());
        for (((((x, v), &r), &m), (&k, &eta)), (f, fd)) in particles.zip(walls).zip(outs) {
            let (fz, fdz) = wall_and_weight(k, Some(eta), r, x.z, v.z, m, g);
            f.z += fz;
            fd.z += fdz;
        }
    } else {
        for (((((x, v), &r), &m), &k), f) in particles.zip(stiffness).zip(force.iter_mut()) {
            f.z += wall_and_weight(k, None, r, x.z, v.z, m, g).0;
        }
    }
}

/// The lubrication term of one pair in A p: c n (n · (p_i − p_j)).
#[inline(always)]
fn drag_term(c: f64, n: &V3, dp: V3) -> V3 {
    n * (c * n.dot(&dp))
}

/// out_i = finish(i, p_i, Σ_j c_ij n nᵀ (p_i − p_j)) over particle i's lubricated pairs (the
/// pair part of C p), and Σ p·out chunked as [`sum`]. Over the pairs the solve's set-up kept in
/// `blocks` (`solve_blocks.rs`): serially one block, its p·out summed as it goes; threaded, a
/// block per thread as the fixed-point steps (`explicit_drag::blocks_product`). The same bits.
#[inline]
fn pair_product(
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
        let (mut total, mut chunk) = (0.0, 0.0);
        for i in 0..n {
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
            if (i + 1) % SUM_CHUNK == 0 || i + 1 == n {
                total += chunk;
                chunk = 0.0;
            }
        }
        total
    } else {
        explicit_drag::blocks_product(blocks, p, out, &finish);
        dot(par, p, out)
    }
}

impl Simulation {
    /// Start a simulation: the neighbour list is built and the first forces computed.
    pub fn new(model: Model, particles: Particles, hooks: Vec<Box<dyn ForceHook>>) -> Self {
        let n = particles.len();
        let r_max = particles.radius_m.iter().cloned().fold(0.0, f64::max);
        let mut range = 0.0_f64;
        if let Some(l) = &model.lubrication {
            range = range.max(l.cutoff_ratio * r_max);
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
                        l.cutoff_ratio,
                    )
                })
                .collect(),
            wall_c: vec![0.0; n],
            midpoint: vec![V3::zeros(); n],
            precond: vec![[0.0; 6]; n],
            rows: vec![CgRow::default(); n],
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
        let (explicit_limit, corrected_limit) =
            model.lubrication.as_ref().map_or((0.0, 0.0), |l| (l.explicit_limit, l.corrected_limit));
        let (drag_force, drag_load) =
            if wet { (vec![V3::zeros(); n], vec![0.0; n]) } else { (Vec::new(), Vec::new()) };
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

    /// Advance one step.
    pub fn step(&mut self) {
        let dt = self.model.dt_s;
        let par = self.parallel();
        let t = Instant::now();
        // Where the drag goes. With `drag_after_kick` (the default) every step takes it between
        // the first half kick and the drift, so the drift moves with the dragged velocity: a
        // pair pressed through a stiff drag then creeps at F/c, and the 2D bounce's restored
        // energy is the same to 0.1 % at 40 and 320 steps per contact (`kick_drag_drift`, which
        // also books the energy so that the balance closes at second order). The explicit
        // schemes apply the drag the last force pass computed at the velocities the kick was
        // predicted to give (`explicit_drag.rs`).
        // Without it, before the kick: the drift then moves with a velocity the drag has not
        // seen, and a pressed pair creeps (1 + load/2) times too fast. (Until session 11 every
        // step took it before the kick: the 2D bounce restored 0.129 at 40 steps per contact
        // against 0.206 converged.)
        let scheme = self.drag_step;
        let after_kick = self.lub.is_some() && self.drag_after_kick();
        let t3 = if after_kick {
            self.kick_drag_drift(scheme, par, t)
        } else {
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
        };
        self.update_neighbours();
        let t4 = Instant::now();
        self.timing.neighbours_s += (t4 - t3).as_secs_f64();
        let next_scheme = self.compute_forces();
        let t5 = Instant::now();
        self.timing.forces_s += (t5 - t4).as_secs_f64();
        self.kick(0.5 * dt, None, par);
        self.timing.integration_s += t5.elapsed().as_secs_f64();
        if scheme != DragScheme::Solved && self.lub.is_some() {
            self.solver.explicit_steps += 1;
            self.solver.corrected_steps += (scheme == DragScheme::Corrected) as u64;
        }
        self.drag_step = next_scheme;
        self.time_s += dt;
        self.steps += 1;
    }

    /// The drag between the first half kick and the drift (`LubricationModel::drag_after_kick`).
    pub(super) fn drag_after_kick(&self) -> bool {
        self.model.lubrication.as_ref().is_some_and(|l| l.drag_after_kick)
    }

    /// v ← v + h F/m, and then x ← x + dt v if `drift_dt` = Some(dt), in the same pass. With
    /// the dry limit on, also the energy the kick removes through the
    /// dashpot: the kinetic energy changes by exactly h F·(v + v′)/2, which splits linearly over
    /// the parts of F, so the damping share removes −h F_damp·(v + v′)/2 (exact for the scheme,
    /// unlike the power at one velocity times dt).
    fn kick(&mut self, h: f64, drift_dt: Option<f64>, par: bool) {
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

    /// A solved step's first half: the half kick, the drag solved from the kicked velocities
    /// v_a to v_b, and the drift with v_b (`LubricationModel::drag_after_kick`). The solve books
    /// K(v_a) − K(v_b); the kick's h F·(v_a − v_b), the work of the forces on the velocity the
    /// drag then removed before the drift could use it, is taken back from it, F without the
    /// dry-limit dashpot's share (the kick books that one). Then kinetic + elastic + dissipated
    /// energy closes as velocity Verlet's does: the kick's work matches the elastic energy's
    /// change along the drift with v_b. Without that term the booking counted, under a stiff
    /// drag, the kick-and-drag saw-tooth of every step as dissipation (the 2D bounce's balance
    /// error was 0.42 at the default step). Returns when the drift ended (`t` is the step's start).
    fn kick_drag_drift(&mut self, scheme: DragScheme, par: bool, t: Instant) -> Instant {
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
            self.apply_explicit_drag_after_kick(scheme == DragScheme::Corrected);
        } else {
            self.solve_lubrication(par);
            self.last_solve_step = Some(self.steps);
        }
        let t2 = Instant::now();
        self.timing.lubrication_s += (t2 - t1).as_secs_f64();
        let Simulation { particles, lub, force, damping_force, dissipated_lubrication_j, .. } = self;
        let st = lub.as_ref().expect("lubrication state");
        let Particles { velocity_m_s: v, position_m: x, mass_kg: mass, .. } = particles;
        let (f, fd) = (&*force, &*damping_force);
        let conservative = |i: usize| if fd.is_empty() { f[i] } else { f[i] - fd[i] };
        let unused_work = if explicit {
            // The explicit schemes' result v_b is in `p`: it replaces v_a, whose kinetic energy
            // it removed is booked, in the drift's pass.
            let v_b = &st.p;
            let (removed_ke, unused_work) = sum2_each2(par, v, x, |i, v, x| {
                let before = v.norm_squared();
                let removed = v_b[i] - *v;
                *v = v_b[i];
                *x += *v * dt;
                (0.5 * mass[i] * (before - v.norm_squared()), h * conservative(i).dot(&-removed))
            });
            *dissipated_lubrication_j += removed_ke;
            unused_work
        } else {
            // The solve keeps v_b − v_a per particle (its next starting guess).
            let (rows, v) = (&st.rows, &*v);
            sum2_each(par, x, |i, x| {
                *x += v[i] * dt;
                (h * conservative(i).dot(&-rows[i].correction), 0.0)
            })
            .0
        };
        self.dissipated_lubrication_j -= unused_work;
        let t3 = Instant::now();
        self.timing.integration_s += (t3 - t2).as_secs_f64();
        t3
    }

    /// v ← v + dt D/m, the explicit drag over the step, its dissipation booked exactly as the
    /// kick's: −dt D·(v + v′)/2.
    fn apply_explicit_drag(&mut self, par: bool) {
        let dt = self.model.dt_s;
        let (d, inv_m) = (&self.drag_force, &self.inverse_mass);
        let v = &mut self.particles.velocity_m_s;
        self.dissipated_lubrication_j -= 0.5 * dt * kick_work(par, v, None, d, d, inv_m, dt);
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

    /// The per-pair constants of the list just built.
    fn cache_pairs(&mut self) {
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
                        l.cutoff_ratio,
                    );
                    let reach = lim + law.cutoff_gap_m();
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

    /// Explicit forces at the current positions and velocities (and, with the dry limit on,
    /// their dashpot share in `damping_force`), with the explicit drag when this step is
    /// explicit or probes whether the next can be. Returns how the next step integrates the
    /// drag: explicitly while the drag's load is within a limit (within `RETURN_FRACTION` of it
    /// after an implicit step, so that a load near a limit does not switch every step), each
    /// pair's backward Euler up to `explicit_limit` and the corrected scheme up to `corrected_limit`;
    /// solved above. The pass computes the drag for one scheme (the corrected one needs the plain
    /// coefficients): a per-pair pass over the limit hands one step to the solve and has the
    /// next pass compute the corrected drag; a corrected pass well within the per-pair limit has the next
    /// pass compute that.
    fn compute_forces(&mut self) -> DragScheme {
        let (single, corrected) =
            self.model.lubrication.as_ref().map_or((0.0, 0.0), |l| (l.explicit_limit, l.corrected_limit));
        let corrected_on = corrected > single;
        let from_solve = self.drag_step == DragScheme::Solved;
        let probe = !from_solve || self.probe_next || (self.steps + 1) % PROBE_INTERVAL_STEPS == 0;
        let next = if (single > 0.0 || corrected_on) && probe {
            // Handed over from the per-pair scheme, not returning from a stiff stretch.
            let handoff = std::mem::take(&mut self.probe_next);
            let corrected_pass = self.corrected_pass;
            let load = self.explicit_pass(corrected_pass);
            self.solver.largest_drag_load = self.solver.largest_drag_load.max(load);
            let margin = if from_solve && !handoff { RETURN_FRACTION } else { 1.0 };
            if !corrected_pass {
                if load <= margin * single {
                    DragScheme::PerPair
                } else if corrected_on {
                    // The next pass computes the corrected drag; this one's serves one more step if
                    // within the per-pair scheme's own bound (module doc of `explicit_drag.rs`).
                    self.corrected_pass = true;
                    if load <= 1.0 {
                        DragScheme::PerPair
                    } else {
                        self.probe_next = true;
                        DragScheme::Solved
                    }
                } else {
                    DragScheme::Solved
                }
            } else if load <= margin * corrected {
                if load <= RETURN_FRACTION * single {
                    self.corrected_pass = false;
                }
                DragScheme::Corrected
            } else {
                DragScheme::Solved
            }
        } else {
            self.contact_pass();
            DragScheme::Solved
        };
        let Simulation { particles, neighbours, force, hooks, steps, .. } = self;
        for h in hooks.iter_mut() {
            h.prepare(particles, neighbours, *steps);
        }
        for h in hooks.iter() {
            h.add_forces(particles, neighbours, force);
        }
        next
    }

    /// The contacts, the wall and gravity (no drag); threaded by blocks of rows
    /// (`row_blocks.rs`), the same bits.
    fn contact_pass(&mut self) {
        let par = self.parallel();
        let Simulation { model, particles, neighbours, force, damping_force, pairs, wall, blocks, .. } = self;
        let (x, v, rad, mass) =
            (&particles.position_m, &particles.velocity_m_s, &particles.radius_m, &particles.mass_kg);
        let damped = model.dry_damping.is_some();
        let g = model.gravity_m_s2;
        let PairCache { contact: consts, contact_start, .. } = &*pairs;
        // A block's incoming crossing pairs, its rows, then its particles' wall and gravity (no
        // later row touches them).
        let block = |rows: std::ops::Range<usize>, crossing: &[(u32, u32)], f: &mut [V3], fd: &mut [V3]| {
            let (lo, blocked) = (rows.start, par);
            f.iter_mut().for_each(|f| *f = V3::zeros());
            fd.iter_mut().for_each(|f| *f = V3::zeros());
            let here = (&x[rows.clone()], &v[rows.clone()], &rad[rows.clone()], &mass[rows.clone()]);
            let dashpot = if damped { &wall.dashpot[rows.clone()] } else { &[][..] };
            let walls = (&wall.stiffness[rows.clone()], dashpot);
            let pass = match (damped, blocked) {
                (true, false) => pair_rows::<true, false>,
                (false, false) => pair_rows::<false, false>,
                (true, true) => pair_rows::<true, true>,
                (false, true) => pair_rows::<false, true>,
            };
            if damped {
                crossing_contacts::<true>(x, v, crossing, consts, lo, f, fd);
                pass(x, v, rows, contact_start, consts, f, fd);
                serial_wall_pass::<true>(here, g, walls, f, fd);
            } else {
                crossing_contacts::<false>(x, v, crossing, consts, lo, f, fd);
                pass(x, v, rows, contact_start, consts, f, fd);
                serial_wall_pass::<false>(here, g, walls, f, fd);
            }
        };
        if !par {
            block(0..x.len(), &[], force, damping_force);
            return;
        }
        blocks.update(neighbours, pairs, team::threads());
        let crossing = &blocks.crossing_contacts;
        let parts = blocks.split(force).into_iter().zip(blocks.split(damping_force)).enumerate().collect();
        team::for_each_part(parts, |(b, ((rows, f), (_, fd)))| block(rows, &crossing[b], f, fd));
    }

    /// Backward-Euler lubrication: solve (M + dt C) v′ = M v by preconditioned conjugate gradients.
    ///
    /// The pair pass that finds the lubricated pairs also accumulates the preconditioner and the
    /// first product A x₀ (it reads every pair once instead of twice), and the passes over
    /// particles are fused (each computes every per-particle value it can from what it reads).
    fn solve_lubrication(&mut self, par: bool) {
        // After explicit steps the preconditioner belongs to positions long gone.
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
        let LubState { blocks: kept, wall_law, wall_c, midpoint: xm, precond, rows, p, q, .. } = st;
        // b = M v; start from x₀ = v + the last correction (p = x₀, the vector A is first
        // applied to); the kinetic energy and ‖b‖ on the way.
        let (ke_before, b_norm2) = {
            let v = &particles.velocity_m_s;
            sum2_each2(par, rows, p, |i, row, pi| {
                let vi = v[i];
                row.b = vi * mass[i];
                row.x = vi + row.correction;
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
        each(par, wall_c, |i, wc| *wc = wall_law[i].coefficient(xm[i].z - rad[i]));
        let refresh = stale || solver.solves % PRECONDITIONER_REFRESH_SOLVES == 0;
        // The lubricated pairs kept by blocks of rows (one serially, `solve_blocks.rs`), each
        // pair's preconditioner block and drag on x₀ added to i and subtracted from j: the
        // later passes read only them.
        let (ranges, crossing) = blocks.for_pass(par, nl, pairs, n);
        explicit_drag::ExplicitBlock::set_rows(kept, &ranges);
        let setup =
            solve_blocks::Setup { nl, laws: &pairs.lubrication, midpoint: xm, start: &*p, mass, dt, refresh };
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
            rows.iter_mut().for_each(|r| r.correction = V3::zeros());
            return;
        }
        let (wc, kept, q_pairs) = (&*wall_c, &*kept, &*q);
        // A p = M p + dt (C p + the wall's β μ term), from the pair part of C p.
        let finish = |i: usize, pi: &V3, pair_part: V3| -> V3 {
            let mut acc = pair_part;
            acc.z += wc[i] * pi.z;
            pi * mass[i] + acc * dt
        };
        // The preconditioner (M + dt Σ w d dᵀ + the wall, inverted), r = b − A x₀, z = P r,
        // p = z.
        let (rr, mut rz) = sum2_each3(par, rows, p, precond, |i, row, pi, pc| {
            let (mut bi, pair_part) = (*pc, q_pairs[i]);
            if refresh {
                bi[2] += dt * wc[i];
                let m = mass[i];
                *pc = sym_inverse(&bi, || [1.0 / m, 1.0 / m, 1.0 / m, 0.0, 0.0, 0.0]);
            }
            row.r = row.b - finish(i, &row.x, pair_part);
            row.z = sym_mul(pc, &row.r);
            *pi = row.z;
            (row.r.norm_squared(), row.r.dot(&row.z))
        });
        let pc = &*precond;
        // q = A p with Σ p·q (chunked as `sum`).
        let apply = |p: &[V3], out: &mut [V3]| -> f64 { pair_product(par, kept, p, out, finish) };
        let b_norm = b_norm2.sqrt();
        let tol = lm.tolerance * b_norm;
        let mut iterations = 0u64;
        let mut converged = rr.sqrt() <= tol;
        if !converged {
            while iterations < lm.max_iterations as u64 {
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
        let v = &mut particles.velocity_m_s;
        let (ke_after, _) = sum2_each2(par, rows, v, |i, row, vi| {
            row.correction = row.x - *vi;
            *vi = row.x;
            (0.5 * mass[i] * vi.norm_squared(), 0.0)
        });
        *dissipated_lubrication_j += ke_before - ke_after;
        solver.solves += 1;
        solver.iterations += iterations;
        solver.max_iterations = solver.max_iterations.max(iterations);
        if !converged {
            solver.unconverged += 1;
        }
    }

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
                cutoff_ratio: 0.5,
                tolerance: 1e-10,
                max_iterations: 100,
                explicit_limit,
                corrected_limit,
                drag_after_kick: true,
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

    #[test]
    fn symmetric_inverse_is_the_inverse() {
        let m: Sym = [4.0, 5.0, 6.0, 1.0, 0.5, -0.7];
        let inv = sym_inverse(&m, || [0.0; 6]);
        for e in [V3::x(), V3::y(), V3::z(), V3::new(0.3, -1.0, 2.0)] {
            let back = sym_mul(&m, &sym_mul(&inv, &e));
            assert!((back - e).norm() < 1e-12, "{back:?} vs {e:?}");
        }
        assert_eq!(sym_inverse(&[0.0; 6], || [1.0; 6]), [1.0; 6]);
    }
}
