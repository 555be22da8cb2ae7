//! Whether a resolved scene can run: on this machine (particles, memory, steps and time, against
//! what the machine has; `run.allow_huge = true` or `--allow-huge` goes beyond) and within the
//! model (a step longer than the run, a contact overlapping more than the contact law describes,
//! a drag solve that double precision cannot converge). `scene::resolve` refuses what fails,
//! naming the field, so `check`, `simulate` and `sweep plan` refuse it before any work.

use crate::config::Checker;
use crate::error::Result;
use crate::physics;
use crate::sim::effects::{self, Effect};
use crate::sim::scene::{ResolvedScene, RunSpec};
use serde::Serialize;

/// Memory a run holds per particle (bytes): measured peak resident size 1.4 kB per particle for a
/// wet 3D drop (29,379 particles, 51.9 MB; 2,873 particles, 13.7 MB), rounded up for the packing
/// and the outputs.
pub const BYTES_PER_PARTICLE: f64 = 2048.0;
/// Memory a run holds whatever its size (bytes).
pub const BASE_BYTES: f64 = 64.0 * 1024.0 * 1024.0;
/// Particle-steps per second and thread assumed for the time estimate: the release build's dry
/// drop runs 2–4e7 and its wet drop about 7e6 (README), so this errs on the quick side.
pub const PARTICLE_STEPS_PER_S_PER_THREAD: f64 = 1e7;
/// The longest run accepted without `allow_huge` (s): 30 days at the estimate above.
pub const LONGEST_RUN_S: f64 = 30.0 * 86400.0;
/// The largest peak overlap of a contact at the closing speed, in radii: the Hertz law is a
/// small-overlap law, and at half a radius a particle's centre would be inside its neighbour's
/// half.
pub const LARGEST_OVERLAP_OVER_RADIUS: f64 = 0.5;
/// Steps past which `time += dt` no longer advances the time exactly (2^52).
pub const MOST_STEPS: f64 = 4_503_599_627_370_496.0;

/// What a run will take, estimated before it starts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Particles the drop will hold.
    pub particles: f64,
    /// Steps of the run.
    pub steps: f64,
    /// Memory the run holds (bytes).
    pub memory_bytes: f64,
    /// Memory this machine has available now (bytes), if known.
    pub available_memory_bytes: Option<f64>,
    /// Threads this machine offers.
    pub threads: usize,
    /// Wall time on all of them at [`PARTICLE_STEPS_PER_S_PER_THREAD`] (s).
    pub wall_time_s: f64,
    /// Peak overlap of a contact at the closing speed (`sim::overlap_limits::closing_speed_m_s`),
    /// in radii.
    pub peak_overlap_over_radius: f64,
    /// Bound of the drag's load dt·Z·c/m at contact (0 without lubrication).
    pub drag_load: f64,
}

impl Estimate {
    /// Estimate the run of `scene`.
    pub fn of(scene: &ResolvedScene) -> Estimate {
        let particles = crate::sim::packing::expected_count_f64(scene);
        let steps = scene.duration_s / scene.dt_s;
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        let p = &scene.particle;
        let r = p.min_radius_m();
        let m = physics::sphere_mass_kg(r, p.density_kg_m3);
        let v = crate::sim::overlap_limits::closing_speed_m_s(scene);
        let overlap = |reduced_mass: f64, r_eff: f64| {
            physics::hertz_peak_overlap_m(
                reduced_mass,
                v,
                physics::hertz_stiffness(p.youngs_modulus_pa, r_eff),
            )
        };
        let peak = overlap(0.5 * m, 0.5 * r).max(overlap(m, r)) / r;
        Estimate {
            particles,
            steps,
            memory_bytes: BASE_BYTES + particles * BYTES_PER_PARTICLE,
            available_memory_bytes: available_memory_bytes(),
            threads,
            wall_time_s: particles * steps / (PARTICLE_STEPS_PER_S_PER_THREAD * threads as f64),
            peak_overlap_over_radius: peak,
            drag_load: if scene.has(Effect::Lubrication) {
                effects::drag_load_at_contact(scene)
            } else {
                0.0
            },
        }
    }

    /// One line for `check`.
    pub fn describe(&self) -> String {
        let memory = match self.available_memory_bytes {
            Some(a) => format!("{} of {} available", bytes(self.memory_bytes), bytes(a)),
            None => bytes(self.memory_bytes),
        };
        format!(
            "about {:.0} particles × {:.0} steps, {memory}, about {} on {} threads",
            self.particles,
            self.steps.ceil(),
            duration(self.wall_time_s),
            self.threads
        )
    }
}

/// Refuse a scene that cannot run (see the module docs). `run` says which duration field was
/// given; `allow_huge` lifts the machine's limits, not the model's.
/// `viscosity_field` is the field that set μ (`liquid.viscosity_pa_s`, `liquid.stokes` or
/// `liquid.name`).
pub fn check(c: &Checker, scene: &ResolvedScene, run: &RunSpec, viscosity_field: &str) -> Result<()> {
    let e = Estimate::of(scene);
    let duration_field = if run.duration_s.is_some() { "run.duration_s" } else { "run.duration_t0" };
    let dt = scene.dt_s;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(c.fail(
            "particle.youngs_modulus_pa",
            format!(
                "the time step comes out as {dt:e} s: the contact time cannot be computed from these inputs"
            ),
        ));
    }
    if e.peak_overlap_over_radius > LARGEST_OVERLAP_OVER_RADIUS {
        return Err(c.fail(
            "drop.impact_speed_m_s",
            format!(
                "at a closing speed of {:.4e} m/s two particles with E = {:.4e} Pa overlap {:.3} radii at the \
                 deepest, beyond the {LARGEST_OVERLAP_OVER_RADIUS} the Hertz contact law can describe: lower \
                 the speed or raise particle.youngs_modulus_pa",
                crate::sim::overlap_limits::closing_speed_m_s(scene),
                scene.particle.youngs_modulus_pa,
                e.peak_overlap_over_radius
            ),
        ));
    }
    if dt > scene.duration_s {
        return Err(c.fail(
            duration_field,
            format!(
                "the run ({:.4e} s) is shorter than one time step ({dt:.4e} s, a contact of {:.4e} s / {} steps): \
                 nothing would be simulated; lengthen the run or check the particle's density and modulus \
                 and the drop's speed",
                scene.duration_s,
                dt * scene.numerics.steps_per_contact,
                scene.numerics.steps_per_contact
            ),
        ));
    }
    if e.steps > MOST_STEPS {
        return Err(c.fail(
            duration_field,
            format!(
                "{:.3e} steps of {dt:.4e} s: past 2^52 steps the time no longer advances by a step",
                e.steps
            ),
        ));
    }
    // The solve's residual cannot fall below about ε κ with κ ≈ 1 + load, the condition number
    // of M + dt C.
    let reachable_load = scene.numerics.solver_tolerance / f64::EPSILON;
    if e.drag_load > reachable_load {
        return Err(c.fail(
            viscosity_field,
            format!(
                "μ = {:.4e} Pa·s loads the drag solve {:.3e} times a particle's inertia per step; in double \
                 precision the solve cannot reach numerics.solver_tolerance = {:e} above a load of {:.1e} \
                 (every step would stop unconverged)",
                scene.liquid.viscosity_pa_s, e.drag_load, scene.numerics.solver_tolerance, reachable_load
            ),
        ));
    }
    if run.allow_huge {
        return Ok(());
    }
    // The setting in its Python name (`allow_huge`); a command names its flag instead.
    let beyond = "; set run.allow_huge = true (allow_huge) to run it anyway";
    if let Some(available) = e.available_memory_bytes {
        if e.memory_bytes > available {
            let field =
                if scene.drop.particle_count.is_some() { "drop.particle_count" } else { "drop.diameter_m" };
            return Err(c.fail(
                field,
                format!(
                    "about {:.0} particles need about {} of memory; this machine has {} available{beyond}",
                    e.particles,
                    bytes(e.memory_bytes),
                    bytes(available)
                ),
            ));
        }
    }
    if e.wall_time_s > LONGEST_RUN_S {
        return Err(c.fail(
            duration_field,
            format!(
                "about {:.0} particles × {:.3e} steps of {dt:.4e} s would take about {} on this machine's {} \
                 threads (at {PARTICLE_STEPS_PER_S_PER_THREAD:e} particle-steps/s each), more than {}{beyond}",
                e.particles,
                e.steps,
                duration(e.wall_time_s),
                e.threads,
                duration(LONGEST_RUN_S)
            ),
        ));
    }
    Ok(())
}

/// Memory this process may still take: the smaller of the system's available memory and what
/// its control group allows beyond its use (Linux); `None` elsewhere.
fn available_memory_bytes() -> Option<f64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())?;
    let mut available = kb * 1024.0;
    let read = |p: &str| std::fs::read_to_string(p).ok().and_then(|t| t.trim().parse::<f64>().ok());
    if let (Some(max), Some(current)) =
        (read("/sys/fs/cgroup/memory.max"), read("/sys/fs/cgroup/memory.current"))
    {
        available = available.min((max - current).max(0.0));
    }
    Some(available)
}

fn bytes(b: f64) -> String {
    const UNITS: [&str; 6] = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = b;
    let mut unit = 0;
    while v >= 1000.0 && unit + 1 < UNITS.len() {
        v /= 1000.0;
        unit += 1;
    }
    if unit + 1 == UNITS.len() && v >= 1000.0 {
        return format!("{b:.3e} B");
    }
    format!("{v:.1} {}", UNITS[unit])
}

fn duration(s: f64) -> String {
    if !s.is_finite() || s > 3.156e9 {
        format!("{:.3e} years", s / 3.156e7)
    } else if s >= 2.0 * 86400.0 {
        format!("{:.1} days", s / 86400.0)
    } else if s >= 2.0 * 3600.0 {
        format!("{:.1} hours", s / 3600.0)
    } else if s >= 120.0 {
        format!("{:.1} minutes", s / 60.0)
    } else {
        format!("{s:.2} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_durations_read_well() {
        assert_eq!(bytes(5.6e13), "56.0 TB");
        assert_eq!(bytes(2048.0), "2.0 kB");
        assert_eq!(duration(30.0 * 86400.0), "30.0 days");
        assert_eq!(duration(90.0), "90.00 s");
        assert!(duration(1e12).ends_with("years"));
    }

    #[test]
    fn a_run_beyond_the_machine_names_the_setting_that_lifts_the_limit_not_a_flag() {
        let text = "[particle]\nname = \"P2\"\n[liquid]\nname = \"water\"\n[drop]\nshape = \"sphere\"\n\
                    impact_speed_m_s = 1.0\npacking_fraction = 0.59\n[run]\nduration_t0 = 5\n";
        let big = crate::config::Override::parse("drop.diameter_m=1").unwrap();
        let e = crate::sim::scene::scene_from_toml(text, &[big]).unwrap_err();
        let message = e.to_string();
        assert!(e.is_bad_input(), "{message}");
        assert!(message.contains("drop.diameter_m") && message.contains("TB"), "{message}");
        assert!(message.contains("set run.allow_huge = true (allow_huge) to run it anyway"), "{message}");
        assert!(!message.contains("--"), "a command-line flag in a library message: {message}");
    }
}
