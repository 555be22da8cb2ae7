//! One sphere onto the wall, two spheres head-on, and a 2D disc onto the wall through liquid:
//! the restitution e by the simulator against the same force law's ODE, integrated here.
//!
//! The ODE is the gap's, m* s'' = K (−s)^{3/2} − c(s) s' with the simulator's own drag law
//! (`Law::coefficient`, zero beyond the cut-off) and Hertz stiffness, from the cut-off at −U
//! (the free flight to it is exact), by classical RK4 at 1/`REFERENCE_SUBSTEPS` of the default
//! step, each step that crosses contact (s = 0, where the Hertz force's derivative jumps) cut
//! there. e is the speed at which the gap reopens (the contact's end, s = 0) over U, each side
//! interpolated linearly to s = 0 within its step: the restitution of the contact, which the
//! drag's switch-on at the cut-off and the contact's own drag decide (below
//! St_w ≈ 2 ln((h_c + R_l)/R_l)/4 the drag of the way out then stops the particle inside the
//! cut-off, so a speed back at the cut-off would be 0). 0 if the gap never closes or never
//! reopens within `CONTACT_TIMES` (an overdamped contact: at St_w ≤ 1.05 the sphere reaches the
//! wall at under 6 % of U and creeps back as the Hertz force fades).
//! Shared by `tests/sim_ode_reference.rs` and `benches/convergence.rs`.

#![allow(dead_code)]

use nalgebra::Vector3;
use splashlab::physics::{hertz_contact_time_s, hertz_stiffness, sphere_mass_kg};
use splashlab::sim::effects::lubrication::{Geometry, Law};
use splashlab::sim::integrate::{LubricationModel, Model, Simulation};
use splashlab::sim::numerics::Numerics;
use splashlab::sim::particles::Particles;

pub const R: f64 = 138e-6;
pub const RHO: f64 = 3840.0;
pub const E: f64 = 50e6;
pub const U: f64 = 1.0;
pub const CUTOFF: f64 = 0.5;
pub const ROUGHNESS: f64 = 0.01;
/// The reference's RK4 steps per default step.
pub const REFERENCE_SUBSTEPS: f64 = 400.0;
/// The default steps per contact (`Numerics::steps_per_contact`).
pub const DEFAULT_STEPS: f64 = 40.0;
/// A run gives up after this many contact times (at twice U): the flight to the wall takes
/// about 10, and an overdamped contact (the particle creeping back towards s = 0 as the Hertz
/// force fades) never ends.
pub const CONTACT_TIMES: f64 = 400.0;

/// What falls: a sphere onto the wall, two spheres head-on, a disc (2D, cylinder law) onto the
/// wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Wall,
    Pair,
    Disc,
}

/// One case: what falls and its Stokes number St = m* U/(c-scale), μ = (2/9) ρ r_p U / St.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    pub kind: Kind,
    pub stokes: f64,
}

impl Case {
    pub fn name(&self) -> &'static str {
        match self.kind {
            Kind::Wall => "sphere onto the wall",
            Kind::Pair => "two spheres head-on",
            Kind::Disc => "2D disc onto the wall (cylinder law)",
        }
    }
    pub fn mu(&self) -> f64 {
        2.0 / 9.0 * RHO * R * U / self.stokes
    }
    fn mass(&self) -> f64 {
        sphere_mass_kg(R, RHO)
    }
    fn reduced_mass(&self) -> f64 {
        if self.kind == Kind::Pair {
            0.5 * self.mass()
        } else {
            self.mass()
        }
    }
    fn stiffness(&self) -> f64 {
        hertz_stiffness(E, if self.kind == Kind::Pair { 0.5 * R } else { R })
    }
    fn geometry(&self) -> Geometry {
        if self.kind == Kind::Disc {
            Geometry::Cylinder
        } else {
            Geometry::Sphere
        }
    }
    fn law(&self) -> Law {
        if self.kind == Kind::Pair {
            Law::pair(self.geometry(), self.mu(), 0.5 * R, ROUGHNESS, CUTOFF)
        } else {
            Law::wall(self.geometry(), self.mu(), R, ROUGHNESS, CUTOFF)
        }
    }
    /// The cut-off gap (the pair law's scale is 2 R_eff = r_p, as the wall's).
    fn cutoff_gap(&self) -> f64 {
        CUTOFF * R
    }
    /// The scenes' default step: the shorter of the pair's and the wall's Hertz contact time at
    /// twice the impact speed, over 40 (`effects::time_step`).
    pub fn default_dt(&self) -> f64 {
        let m = self.mass();
        let pair = hertz_contact_time_s(0.5 * m, 2.0 * U, hertz_stiffness(E, 0.5 * R));
        let wall = hertz_contact_time_s(m, 2.0 * U, hertz_stiffness(E, R));
        pair.min(wall) / DEFAULT_STEPS
    }

    /// e of the ODE (module doc).
    pub fn reference(&self) -> f64 {
        let (m, k, law, cut) = (self.reduced_mass(), self.stiffness(), self.law(), self.cutoff_gap());
        let accel = |s: f64, v: f64| {
            let elastic = if s < 0.0 { k * (-s).powf(1.5) } else { 0.0 };
            (elastic - law.coefficient(s) * v) / m
        };
        let rk4 = |s: f64, v: f64, h: f64| {
            let (a1, b1) = (v, accel(s, v));
            let (a2, b2) = (v + 0.5 * h * b1, accel(s + 0.5 * h * a1, v + 0.5 * h * b1));
            let (a3, b3) = (v + 0.5 * h * b2, accel(s + 0.5 * h * a2, v + 0.5 * h * b2));
            let (a4, b4) = (v + h * b3, accel(s + h * a3, v + h * b3));
            (s + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4), v + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4))
        };
        let h = self.default_dt() / REFERENCE_SUBSTEPS;
        let (mut s, mut v) = (cut * (1.0 - 1e-12), -U);
        for _ in 0..(CONTACT_TIMES * DEFAULT_STEPS * REFERENCE_SUBSTEPS) as u64 {
            let (mut s1, mut v1) = rk4(s, v, h);
            if (s > 0.0) != (s1 > 0.0) && s != 0.0 {
                // Cut the step at contact (its linear estimate: the Hertz force is small
                // near s = 0, so a miss of O(h²) costs nothing measurable).
                let f = (s / (s - s1)).clamp(1e-9, 1.0 - 1e-9);
                let (sc, vc) = rk4(s, v, f * h);
                (s1, v1) = rk4(sc, vc, (1.0 - f) * h);
            }
            if v1 > 0.0 && s < 0.0 && s1 >= 0.0 {
                let f = -s / (s1 - s);
                return (v + f * (v1 - v)) / U;
            }
            if s1 > 0.0 && v1.abs() < 1e-9 * U {
                return 0.0;
            }
            (s, v) = (s1, v1);
        }
        0.0
    }

    /// The simulator's e at `steps` per contact (the default step × 40/`steps`), with `numerics`
    /// (the default settings unless the caller changes them).
    pub fn simulated_with(&self, steps: f64, numerics: Numerics) -> f64 {
        let dt = self.default_dt() * DEFAULT_STEPS / steps;
        let mu = self.mu();
        let on_wall = self.kind != Kind::Pair;
        let model = Model {
            dimensions: if self.kind == Kind::Disc { 2 } else { 3 },
            youngs_modulus_pa: E,
            dry_damping: None,
            lubrication: Some(LubricationModel {
                geometry: self.geometry(),
                viscosity_pa_s: if on_wall { 0.0 } else { mu },
                wall_viscosity_pa_s: if on_wall { mu } else { 0.0 },
                roughness_ratio: ROUGHNESS,
                numerics,
            }),
            gravity_m_s2: None,
            dt_s: dt,
            skin_m: 0.2 * R,
        };
        let mass = self.mass();
        let start = 0.6 * R;
        let mut p = Particles::default();
        if on_wall {
            p.push(Vector3::new(0.0, 0.0, R + start), Vector3::new(0.0, 0.0, -U), R, mass);
        } else {
            let z = 100.0 * R;
            p.push(Vector3::new(-R - start / 2.0, 0.0, z), Vector3::new(U / 2.0, 0.0, 0.0), R, mass);
            p.push(Vector3::new(R + start / 2.0, 0.0, z), Vector3::new(-U / 2.0, 0.0, 0.0), R, mass);
        }
        let mut sim = Simulation::new(model, p, Vec::new());
        let gap = |sim: &Simulation| -> (f64, f64) {
            let p = &sim.particles;
            if p.len() == 1 {
                (p.position_m[0].z - R, p.velocity_m_s[0].z)
            } else {
                (
                    (p.position_m[1] - p.position_m[0]).norm() - 2.0 * R,
                    (p.velocity_m_s[1] - p.velocity_m_s[0]).x,
                )
            }
        };
        let mut last = gap(&sim);
        for _ in 0..(CONTACT_TIMES * steps) as u64 {
            sim.step();
            let (s, v) = gap(&sim);
            if last.0 < 0.0 && s >= 0.0 {
                let f = -last.0 / (s - last.0);
                return (last.1 + f * (v - last.1)) / U;
            }
            if s > 0.0 && v.abs() < 1e-9 * U {
                return 0.0;
            }
            last = (s, v);
        }
        0.0
    }

    /// [`Self::simulated_with`] at the default settings.
    pub fn simulated(&self, steps: f64) -> f64 {
        self.simulated_with(steps, Numerics::default())
    }
}
