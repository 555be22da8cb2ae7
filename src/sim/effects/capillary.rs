//! Capillary bridges between neighbouring surface particles (the paper's F_σ).
//!
//! The law is the phenomenological form of Herminghaus (2005) that the paper uses, with its
//! α and s_c refitted to the splash onset:
//!
//! F(s) = 2π σ r α / (1 + c₁ ŝ + c₂ ŝ²),  ŝ = s / L,  L = 2 r √(π(√3/2 − 5/6)),
//!
//! attractive along the line of centres, for surface separations s ≤ s_c = (s_c/r) · r. The
//! paper's fit: α = 2.9, s_c = 0.3 r_p, c₁ = 1.05, c₂ = 2.5.
//!
//! Decisions the paper leaves open (MODEL.md), and what this code does:
//! * **Unequal radii.** r is the pair's effective radius 2 r_i r_j / (r_i + r_j) (the harmonic
//!   mean, which is r_p for equal spheres and is the radius the Derjaguin approximation of a
//!   bridge between unequal spheres uses); L and s_c scale with it.
//! * **Overlap (s ≤ 0).** The force stays at its contact value F(0): a bridge between touching
//!   spheres pulls with a finite force, and the Hertz repulsion, which grows without bound, is
//!   what balances it. The potential continues linearly, so force and energy stay consistent.
//! * **Which bridges exist.** At the start, every pair of neighbouring surface particles with
//!   s ≤ s_c is bridged (the packed drop). A bridge then lives until its pair separates past
//!   s_c, whatever the surface flags do later (a bridge whose particle gets covered keeps its
//!   liquid). Whether a broken bridge may form again is [`BridgeReform`]; the default,
//!   [`BridgeReform::WithinCutoff`], bridges every pair of neighbouring surface particles closer
//!   than s_c, the paper's rule read without memory. [`BridgeReform::OnContact`] forms new
//!   bridges only on contact, as wetted grains do (a liquid bridge forms on contact and ruptures
//!   at a larger distance, Willett et al. 2000); measured below, it leaves the surface that the
//!   spreading drop creates unheld.
//! * **Energy.** A bridge at separation s holds the surface energy W(s) = ∫_s^{s_c} F ds'
//!   (closed form in [`CapillaryLaw::bridge_energy_j`]); the capillary potential is −Σ W. A
//!   bridge breaks at s_c where W = 0, so breaking conserves energy; a bridge that forms at s
//!   releases W(s) at once, which [`Bridges::formation_energy_j`] adds up so the energy budget
//!   can book it as dissipated.
//!
//! With σ = 0 (We_p → ∞) the effect is off: the simulation builds no [`CapillaryEffect`], runs no
//! surface detection and keeps no bridge state.
//!
//! **Measured in the simulator** (`data/scenes/onset-p2-water.toml`: 400 P2 in water, St ≈ 118 U,
//! s_c = 0.3 r_p, 25 t₀, jammed packing, release build, one thread, seeds 1 and 2; ejected of
//! 400; `simulate data/scenes/onset-p2-water.toml --set drop.impact_speed_m_s=U --set run.seed=S --set
//! capillary.alpha=A [--set capillary.bridge_reform=on_contact]` with U = √(We_p/7.36) m/s;
//! 46 runs in 70 s):
//!
//! | We_p | 0.5 | 2 | 5 | 10 | 14 | 20 | 40 |
//! |---|---|---|---|---|---|---|---|
//! | α = 2.9, `within_cutoff` | 0, 0 | 2, 1 | 104, 111 | 264, 294 | 306, 304 | 325, 341 | 382, 378 |
//! | α = 10 | 1, 0 | 4, 0 | 0, 1 | 70, 107 | 281, 138 | 192, 185 | 214, 322 |
//! | α = 16 | 0, 0 | 0, 0 | 2, 1 | 12, 67 | 65, 111 | 195, 136 | 300, 246 |
//! | α = 2.9, `on_contact` | 11, 9 | | | | 340, 280 | | |
//!
//! With `on_contact` both runs ejected 9–11 particles even at We_p = 0.5: particles the
//! spreading drop brings to its surface were bridged only once they touched, so nothing held
//! them. `within_cutoff` removes that floor. The onset (the first tens of particles) rises with
//! α: We_p 2–5 at α = 2.9, 5–10 at α = 10 and at α = 16, which this grid and two seeds cannot
//! tell apart (α = 16 ejects fewer: 65 and 111 against 281 and 138 at We_p 14), so slower than
//! the We_p* ∝ α of a force balance; a few strays (1–4) leave below the onset.
//! `splashlab calibrate` fits α on more seeds (`reports/calibration`). What the bridges cost per
//! step: `docs/performance.md` (`cargo bench --bench sim -- --quick capillary`).

use crate::sim::effects::ForceHook;
use crate::sim::neighbours::NeighbourList;
use crate::sim::particles::Particles;
use crate::sim::scene::ResolvedScene;
use crate::sim::surface::{detect_surface, CellGrid, SurfaceDetection, SurfaceField};
use crate::sim::team;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Whether a bridge may form after the start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BridgeReform {
    /// Only the bridges of the packed drop at the start; a broken bridge is gone for good (the
    /// paper's words taken literally: bridges "vanish").
    Never,
    /// Two surface particles that touch (s ≤ 0) form a bridge.
    OnContact,
    /// Every pair of surface particles closer than s_c is bridged, the bridge re-forming as soon
    /// as a pair comes back within s_c (no hysteresis; a stateless reading of the paper). The
    /// default: with `OnContact`, particles that come to the surface as the drop spreads are
    /// held by nothing until they touch, and 9–11 of 400 escape even at We_p = 0.5 (the table
    /// in the module doc).
    #[default]
    WithinCutoff,
}

/// The capillary bridge force law and its parameters (the scene's `[capillary]` table, with σ
/// from the liquid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapillaryLaw {
    /// Surface tension σ of the liquid, N/m.
    pub surface_tension_n_m: f64,
    /// Prefactor α (paper: 2.9).
    pub alpha: f64,
    /// Rupture distance over the pair's effective radius, s_c / r (paper: 0.3).
    pub s_c_over_r: f64,
    /// Linear coefficient c₁ of the denominator (paper: 1.05).
    pub c1: f64,
    /// Quadratic coefficient c₂ of the denominator (paper: 2.5).
    pub c2: f64,
}

impl Default for CapillaryLaw {
    /// The paper's fit with water's surface tension.
    fn default() -> Self {
        Self { surface_tension_n_m: 0.072, alpha: 2.9, s_c_over_r: 0.3, c1: 1.05, c2: 2.5 }
    }
}

/// 2 √(π(√3/2 − 5/6)) ≈ 0.64095: the length scale of ŝ in units of the radius (a literal so the
/// force needs no square root; a unit test checks it against the expression).
pub const SEPARATION_SCALE_OVER_R: f64 = 0.640952941673044;

/// 2 √(π(√3/2 − 5/6)), the same as [`SEPARATION_SCALE_OVER_R`].
pub fn separation_scale_over_r() -> f64 {
    SEPARATION_SCALE_OVER_R
}

/// Effective radius of a pair for the bridge law: 2 r_i r_j / (r_i + r_j).
pub fn pair_radius(ri: f64, rj: f64) -> f64 {
    2.0 * ri * rj / (ri + rj)
}

impl CapillaryLaw {
    /// Rupture distance s_c for a pair of effective radius `r`, m.
    pub fn cutoff_m(&self, r: f64) -> f64 {
        self.s_c_over_r * r
    }

    /// Magnitude of the attractive force at surface separation `s` (m) for effective radius `r`:
    /// F(max(s, 0)) up to s_c, zero beyond.
    pub fn force_n(&self, s: f64, r: f64) -> f64 {
        if s > self.cutoff_m(r) {
            return 0.0;
        }
        let x = s.max(0.0) / (separation_scale_over_r() * r);
        2.0 * std::f64::consts::PI * self.surface_tension_n_m * r * self.alpha
            / (1.0 + self.c1 * x + self.c2 * x * x)
    }

    /// Surface energy held by a bridge at separation `s`: W(s) = ∫_s^{s_c} F ds' (J), zero past
    /// s_c, continued linearly with slope −F(0) at overlap.
    pub fn bridge_energy_j(&self, s: f64, r: f64) -> f64 {
        let sc = self.cutoff_m(r);
        if s >= sc {
            return 0.0;
        }
        let len = separation_scale_over_r() * r;
        let f0 = 2.0 * std::f64::consts::PI * self.surface_tension_n_m * r * self.alpha;
        let from = s.max(0.0);
        let above = f0
            * len
            * (antiderivative(sc / len, self.c1, self.c2) - antiderivative(from / len, self.c1, self.c2));
        above + f0 * (from - s)
    }
}

/// ∫₀^x dx' / (1 + b x' + a x'²) for x ≥ 0 and a, b ≥ 0 (the shapes the law allows), in closed
/// form for each sign of the discriminant.
fn antiderivative(x: f64, b: f64, a: f64) -> f64 {
    if a.abs() < 1e-300 {
        return if b.abs() < 1e-300 { x } else { (1.0 + b * x).ln() / b };
    }
    let d = 4.0 * a - b * b;
    if d > 0.0 {
        let q = d.sqrt();
        2.0 / q * (((2.0 * a * x + b) / q).atan() - (b / q).atan())
    } else if d < 0.0 {
        // Partial fractions: roots x± of a x² + b x + 1, both negative for a, b > 0.
        let q = (-d).sqrt();
        let g = |t: f64| ((2.0 * a * t + b - q) / (2.0 * a * t + b + q)).abs().ln() / q;
        g(x) - g(0.0)
    } else {
        // (1 + b x / 2)² with a = b²/4.
        let h = b / 2.0;
        x / (1.0 + h * x)
    }
}

/// The set of bridged pairs and what the bridges did so far. Kept only while the effect is on.
#[derive(Debug, Clone, Default)]
pub struct Bridges {
    /// Bridged pairs (i < j), in the order they formed (deterministic).
    pairs: Vec<(u32, u32)>,
    /// Each particle's bridge partners: a few entries, so a linear search beats a hash set.
    partners: Vec<Vec<u32>>,
    /// Bridges broken so far.
    pub broken: usize,
    /// Bridges formed after the start.
    pub formed: usize,
    /// Energy released by bridges that formed after the start, Σ W(s_formation), J.
    pub formation_energy_j: f64,
}

fn key(i: usize, j: usize) -> (u32, u32) {
    if i < j {
        (i as u32, j as u32)
    } else {
        (j as u32, i as u32)
    }
}

fn separation(positions: &[[f64; 3]], radii: &[f64], i: usize, j: usize) -> ([f64; 3], f64, f64) {
    let d = [
        positions[i][0] - positions[j][0],
        positions[i][1] - positions[j][1],
        positions[i][2] - positions[j][2],
    ];
    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    (d, dist, dist - radii[i] - radii[j])
}

impl Bridges {
    /// Number of bridges now.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// No bridge left.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Whether `i` and `j` are bridged.
    pub fn contains(&self, i: usize, j: usize) -> bool {
        self.partners.get(i).is_some_and(|p| p.contains(&(j as u32)))
    }

    /// The bridged pairs (i < j).
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// Add a bridge (no-op if it exists); returns whether it was new.
    pub fn insert(&mut self, i: usize, j: usize) -> bool {
        if i == j || self.contains(i, j) {
            return false;
        }
        let need = i.max(j) + 1;
        if self.partners.len() < need {
            self.partners.resize_with(need, Vec::new);
        }
        self.partners[i].push(j as u32);
        self.partners[j].push(i as u32);
        self.pairs.push(key(i, j));
        true
    }

    /// Drop the bridges whose pair separated past s_c, then add each bridge's force to `forces`.
    pub fn apply(
        &mut self,
        law: &CapillaryLaw,
        positions: &[[f64; 3]],
        radii: &[f64],
        forces: &mut [[f64; 3]],
    ) {
        let partners = &mut self.partners;
        let mut broken = 0;
        self.pairs.retain(|&(a, b)| {
            let (i, j) = (a as usize, b as usize);
            let r = pair_radius(radii[i], radii[j]);
            let (d, dist, s) = separation(positions, radii, i, j);
            if s > law.cutoff_m(r) {
                partners[i].retain(|&x| x != b);
                partners[j].retain(|&x| x != a);
                broken += 1;
                return false;
            }
            let f = law.force_n(s, r);
            if dist > 0.0 {
                // Attractive: i is pulled towards j and j towards i.
                for k in 0..3 {
                    let fk = f * d[k] / dist;
                    forces[i][k] -= fk;
                    forces[j][k] += fk;
                }
            }
            true
        });
        self.broken += broken;
    }

    /// Drop the bridges whose pair separated past s_c (no forces).
    pub fn break_stretched(&mut self, law: &CapillaryLaw, positions: &[[f64; 3]], radii: &[f64]) {
        let partners = &mut self.partners;
        let mut broken = 0;
        self.pairs.retain(|&(a, b)| {
            let (i, j) = (a as usize, b as usize);
            let (_, _, s) = separation(positions, radii, i, j);
            if s > law.cutoff_m(pair_radius(radii[i], radii[j])) {
                partners[i].retain(|&x| x != b);
                partners[j].retain(|&x| x != a);
                broken += 1;
                return false;
            }
            true
        });
        self.broken += broken;
    }

    /// The bridge partners of particle `i` (in the order the bridges formed).
    pub fn partners_of(&self, i: usize) -> &[u32] {
        self.partners.get(i).map_or(&[], |p| p.as_slice())
    }

    /// Surface energy the bridges hold, Σ W(s) (J), without changing anything.
    pub fn energy_j(&self, law: &CapillaryLaw, positions: &[[f64; 3]], radii: &[f64]) -> f64 {
        self.pairs
            .iter()
            .map(|&(a, b)| {
                let (i, j) = (a as usize, b as usize);
                let (_, _, s) = separation(positions, radii, i, j);
                law.bridge_energy_j(s, pair_radius(radii[i], radii[j]))
            })
            .sum()
    }
}

/// Settings of the capillary effect beyond the force law.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CapillarySettings {
    /// Whether and how bridges form after the start. Default `within_cutoff`.
    pub reform: BridgeReform,
    /// Surface detection settings.
    pub surface: SurfaceDetection,
}

/// The capillary effect's whole state: law, settings, surface flags, bridges, and the candidate
/// pairs (surface pairs near enough to bridge) it checks for new bridges every step.
#[derive(Debug, Clone)]
pub struct CapillaryEffect {
    /// The force law.
    pub law: CapillaryLaw,
    /// Reform rule and surface detection settings.
    pub settings: CapillarySettings,
    /// Surface flags from the last re-flag.
    pub surface: SurfaceField,
    /// The bridges.
    pub bridges: Bridges,
    candidates: Vec<(u32, u32)>,
    candidate_origin: Vec<[f64; 3]>,
    skin_m: f64,
    steps: usize,
}

impl CapillaryEffect {
    /// Start the effect on a packed drop: flag the surface and bridge every pair of neighbouring
    /// surface particles closer than s_c.
    pub fn new(
        law: CapillaryLaw,
        settings: CapillarySettings,
        positions: &[[f64; 3]],
        radii: &[f64],
        dimensions: usize,
    ) -> Self {
        let rmax = radii.iter().cloned().fold(0.0, f64::max);
        let mut effect = CapillaryEffect {
            law,
            settings,
            surface: SurfaceField::default(),
            bridges: Bridges::default(),
            candidates: Vec::new(),
            candidate_origin: Vec::new(),
            skin_m: law.cutoff_m(rmax).max(0.1 * rmax),
            steps: 0,
        };
        effect.reflag(positions, radii, dimensions);
        for &(a, b) in &effect.candidates {
            let (i, j) = (a as usize, b as usize);
            let (_, _, s) = separation(positions, radii, i, j);
            if s <= law.cutoff_m(pair_radius(radii[i], radii[j])) {
                effect.bridges.insert(i, j);
            }
        }
        effect
    }

    /// Surface energy the bridges hold now, Σ W(s) (J): the `capillary_energy_j` of the
    /// timeseries. The capillary potential energy is minus this.
    pub fn energy_j(&self, positions: &[[f64; 3]], radii: &[f64]) -> f64 {
        self.bridges.energy_j(&self.law, positions, radii)
    }

    /// Re-run surface detection and rebuild the candidate pairs among surface particles.
    pub fn reflag(&mut self, positions: &[[f64; 3]], radii: &[f64], dimensions: usize) {
        self.surface = detect_surface(positions, radii, dimensions, &self.settings.surface);
        self.rebuild_candidates(positions, radii);
    }

    fn rebuild_candidates(&mut self, positions: &[[f64; 3]], radii: &[f64]) {
        let rmax = radii.iter().cloned().fold(0.0, f64::max);
        let range = 2.0 * rmax + self.law.cutoff_m(rmax) + self.skin_m;
        let flags = &self.surface.is_surface;
        let mut candidates = Vec::new();
        CellGrid::new(positions, range).for_each_pair(positions, range, |i, j, _, _| {
            if flags[i] && flags[j] {
                candidates.push((i as u32, j as u32));
            }
        });
        self.candidates = candidates;
        self.candidate_origin = positions.to_vec();
    }

    /// The state update of one time step, without forces: re-flag when due, form new bridges by
    /// the reform rule, break stretched ones. The simulator calls this, then gathers the forces
    /// per particle from [`Bridges::partners_of`] (see [`CapillaryHook`]).
    pub fn update(&mut self, positions: &[[f64; 3]], radii: &[f64], dimensions: usize) {
        let interval = self.settings.surface.reflag_interval_steps.max(1);
        if self.settings.reform != BridgeReform::Never {
            if self.steps > 0 && self.steps % interval == 0 {
                self.reflag(positions, radii, dimensions);
            } else if self.moved_more_than_half_skin(positions) {
                self.rebuild_candidates(positions, radii);
            }
            self.form(positions, radii);
        }
        self.steps += 1;
        self.bridges.break_stretched(&self.law, positions, radii);
    }

    /// One time step: re-flag when due, form new bridges by the reform rule, break stretched
    /// ones, add the bridge forces to `forces`. `step` counts from 0.
    pub fn step(
        &mut self,
        positions: &[[f64; 3]],
        radii: &[f64],
        dimensions: usize,
        forces: &mut [[f64; 3]],
    ) {
        let interval = self.settings.surface.reflag_interval_steps.max(1);
        if self.settings.reform != BridgeReform::Never {
            if self.steps > 0 && self.steps % interval == 0 {
                self.reflag(positions, radii, dimensions);
            } else if self.moved_more_than_half_skin(positions) {
                self.rebuild_candidates(positions, radii);
            }
            self.form(positions, radii);
        }
        self.steps += 1;
        self.bridges.apply(&self.law, positions, radii, forces);
    }

    fn moved_more_than_half_skin(&self, positions: &[[f64; 3]]) -> bool {
        let lim2 = (0.5 * self.skin_m).powi(2);
        positions.iter().zip(&self.candidate_origin).any(|(p, o)| {
            let d2 = (p[0] - o[0]).powi(2) + (p[1] - o[1]).powi(2) + (p[2] - o[2]).powi(2);
            d2 > lim2
        })
    }

    fn form(&mut self, positions: &[[f64; 3]], radii: &[f64]) {
        for &(a, b) in &self.candidates {
            let (i, j) = (a as usize, b as usize);
            let r = pair_radius(radii[i], radii[j]);
            let (_, _, s) = separation(positions, radii, i, j);
            // The geometric test first: most candidates are neither touching nor new, and the
            // set lookup costs more than the distance.
            let forms = match self.settings.reform {
                BridgeReform::Never => false,
                BridgeReform::OnContact => s <= 0.0,
                BridgeReform::WithinCutoff => s <= self.law.cutoff_m(r),
            };
            if forms && self.bridges.insert(i, j) {
                self.bridges.formed += 1;
                self.bridges.formation_energy_j += self.law.bridge_energy_j(s, r);
            }
        }
    }

    /// Number of particles flagged as surface at the last re-flag.
    pub fn surface_count(&self) -> usize {
        self.surface.surface_count()
    }

    /// The neighbour range this effect needs from the contact neighbour list: 2 r_max + s_c.
    pub fn range_m(law: &CapillaryLaw, max_radius: f64) -> f64 {
        2.0 * max_radius + law.cutoff_m(max_radius)
    }
}

/// The capillary effect inside the simulator: a [`ForceHook`] around a [`CapillaryEffect`].
///
/// Per step, [`ForceHook::prepare`] runs [`CapillaryEffect::update`] (re-flag, form, break) on a
/// copy of the positions, then [`ForceHook::add_forces`] gathers each particle's bridge forces
/// from its own partner list in parallel: every particle sums its own terms in the order its
/// bridges formed, so the result is the same bits for any thread count. Its energy for the
/// budget is the capillary potential −Σ W(s); the surface energy released by bridges that form
/// after the start is booked as dissipated ([`ForceHook::dissipated_j`]).
pub struct CapillaryHook {
    /// The effect's state.
    pub effect: CapillaryEffect,
    dimensions: usize,
    positions: Vec<[f64; 3]>,
    max_radius_m: f64,
}

impl CapillaryHook {
    /// Start the effect on the particles of a packed drop.
    pub fn new(
        law: CapillaryLaw,
        settings: CapillarySettings,
        particles: &Particles,
        dimensions: usize,
    ) -> Self {
        let positions: Vec<[f64; 3]> = particles.position_m.iter().map(|x| [x.x, x.y, x.z]).collect();
        let effect = CapillaryEffect::new(law, settings, &positions, &particles.radius_m, dimensions);
        let max_radius_m = particles.radius_m.iter().cloned().fold(0.0, f64::max);
        CapillaryHook { effect, dimensions, positions, max_radius_m }
    }

    /// The hook a resolved scene asks for: σ from the liquid, α, s_c, c₁, c₂, the surface
    /// detection and the reform rule (`bridge_reform`) from `[capillary]`.
    pub fn for_scene(scene: &ResolvedScene, particles: &Particles) -> Self {
        let c = &scene.capillary;
        let law = CapillaryLaw {
            surface_tension_n_m: scene.liquid.surface_tension_n_m,
            alpha: c.alpha,
            s_c_over_r: c.s_c_over_r,
            c1: c.c1,
            c2: c.c2,
        };
        let settings = CapillarySettings {
            reform: c.bridge_reform,
            surface: SurfaceDetection {
                support_over_radius: c.surface_kernel_over_radius,
                gradient_cutoff: c.surface_gradient_cutoff,
                reflag_interval_steps: c.surface_interval_steps.min(usize::MAX as u64) as usize,
            },
        };
        CapillaryHook::new(law, settings, particles, scene.dimensions as usize)
    }

    fn surface_energy_j(&self, particles: &Particles) -> f64 {
        let (x, r) = (&particles.position_m, &particles.radius_m);
        self.effect
            .bridges
            .pairs()
            .iter()
            .map(|&(a, b)| {
                let (i, j) = (a as usize, b as usize);
                let s = (x[i] - x[j]).norm() - r[i] - r[j];
                self.effect.law.bridge_energy_j(s, pair_radius(r[i], r[j]))
            })
            .sum()
    }
}

impl ForceHook for CapillaryHook {
    fn name(&self) -> &'static str {
        "capillary"
    }

    fn range_m(&self) -> f64 {
        self.effect.law.cutoff_m(self.max_radius_m)
    }

    fn prepare(&mut self, particles: &Particles, _neighbours: &NeighbourList, _step: u64) {
        for (p, x) in self.positions.iter_mut().zip(&particles.position_m) {
            *p = [x.x, x.y, x.z];
        }
        self.effect.update(&self.positions, &particles.radius_m, self.dimensions);
    }

    fn add_forces(&self, particles: &Particles, _neighbours: &NeighbourList, force: &mut [Vector3<f64>]) {
        let (x, r) = (&particles.position_m, &particles.radius_m);
        let law = &self.effect.law;
        let bridges = &self.effect.bridges;
        let add = |i: usize, f: &mut Vector3<f64>| {
            for &j in bridges.partners_of(i) {
                let j = j as usize;
                let d = x[i] - x[j];
                let dist = d.norm();
                if dist > 0.0 {
                    let s = dist - r[i] - r[j];
                    // Attractive: towards the partner.
                    *f -= d * (law.force_n(s, pair_radius(r[i], r[j])) / dist);
                }
            }
        };
        // Each particle's own sum: the same bits on any thread count.
        if team::threads() > 1 && force.len() >= 1024 {
            team::for_each_part(team::split_aligned(force, 256), |(start, part)| {
                part.iter_mut().enumerate().for_each(|(m, f)| add(start + m, f))
            });
        } else {
            force.iter_mut().enumerate().for_each(|(i, f)| add(i, f));
        }
    }

    fn energy_j(&self, particles: &Particles, _neighbours: &NeighbourList) -> f64 {
        -self.surface_energy_j(particles)
    }

    fn dissipated_j(&self) -> f64 {
        self.effect.bridges.formation_energy_j
    }

    fn bridge_view(&self) -> Option<super::BridgeView<'_>> {
        Some(super::BridgeView { is_surface: &self.effect.surface.is_surface, bridges: &self.effect.bridges })
    }

    fn columns(&self, particles: &Particles) -> Vec<(String, f64)> {
        vec![
            ("surface_particle_count".into(), self.effect.surface_count() as f64),
            ("bridge_count".into(), self.effect.bridges.len() as f64),
            ("capillary_energy_j".into(), self.surface_energy_j(particles)),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separation_scale_literal_is_the_expression() {
        let e = 2.0 * (std::f64::consts::PI * (3f64.sqrt() / 2.0 - 5.0 / 6.0)).sqrt();
        assert!((SEPARATION_SCALE_OVER_R - e).abs() < 1e-15);
    }

    #[test]
    fn energy_closed_form_matches_quadrature() {
        for (c1, c2) in [(1.05, 2.5), (0.0, 0.0), (2.0, 0.0), (3.0, 1.0), (2.0, 1.0), (0.0, 4.0)] {
            let law = CapillaryLaw { c1, c2, ..CapillaryLaw::default() };
            let r: f64 = 1.0e-4;
            for s in [-0.05 * r, 0.0, 0.01 * r, 0.1 * r, 0.29 * r] {
                // Simpson on [max(s,0), s_c], plus the linear part at overlap.
                let (lo, hi) = (s.max(0.0), law.cutoff_m(r));
                let n = 2000;
                let hstep = (hi - lo) / n as f64;
                let mut sum = law.force_n(lo, r) + law.force_n(hi, r);
                for k in 1..n {
                    sum += law.force_n(lo + k as f64 * hstep, r) * if k % 2 == 1 { 4.0 } else { 2.0 };
                }
                let quad = sum * hstep / 3.0 + law.force_n(0.0, r) * (lo - s);
                let closed = law.bridge_energy_j(s, r);
                assert!(
                    (quad - closed).abs() <= 1e-9 * closed.abs().max(1e-18),
                    "c1 {c1} c2 {c2} s {s}: {quad} vs {closed}"
                );
            }
        }
    }
}
