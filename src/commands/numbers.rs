//! `splashlab numbers`: plan an experiment or a simulation.

use crate::cli::NumbersArgs;
use splashlab::config::Checker;
use splashlab::materials::{Materials, Origin};
use splashlab::physics::{ImpactNumbers, CLOSE_PACKING_3D, DEFAULT_STEPS_PER_CONTACT};
use splashlab::sim::overlap_limits::{beyond_hertz_range, HERTZ_RANGE_OVERLAP_OVER_RADIUS};
use splashlab::Error;
use std::path::Path;

pub fn run(a: NumbersArgs) -> anyhow::Result<()> {
    // clap requires one of the two names and refuses both.
    let speed_m_s = match (a.impact_speed_m_s, a.speed_m_s) {
        (Some(u), _) => u,
        (None, Some(u)) => {
            eprintln!(
                "warning: --speed-m-s is an old name: read as --impact-speed-m-s (rename it in the command)"
            );
            u
        }
        (None, None) => {
            return Err(Error::usage("--impact-speed-m-s", "give the impact speed U (m/s)").into())
        }
    };
    let materials = Materials::with_user_file(a.materials.as_deref())?;
    let particle =
        materials.particle_if_named(a.particle.as_deref(), &Origin::Option("--particle".into()))?;
    let liquid = materials.liquid_if_named(a.liquid.as_deref(), &Origin::Option("--liquid".into()))?;
    let need = |opt: &str, what: &str| Error::usage(opt, format!("give --particle or {opt} for the {what}"));
    let radius_m =
        a.radius_m.or(particle.as_ref().map(|p| p.radius_m)).ok_or_else(|| need("--radius-m", "radius"))?;
    let density = a
        .density_kg_m3
        .or(particle.as_ref().map(|p| p.density_kg_m3))
        .ok_or_else(|| need("--density-kg-m3", "particle density"))?;
    let viscosity = a
        .viscosity_pa_s
        .or(liquid.as_ref().map(|l| l.viscosity_pa_s))
        .ok_or_else(|| Error::usage("--viscosity-pa-s", "give --liquid or --viscosity-pa-s"))?;
    let sigma = a
        .surface_tension_n_m
        .or(liquid.as_ref().map(|l| l.surface_tension_n_m))
        .ok_or_else(|| Error::usage("--surface-tension-n-m", "give --liquid or --surface-tension-n-m"))?;
    let youngs = a
        .youngs_pa
        .or(particle.as_ref().map(|p| p.simulation_youngs_modulus_pa))
        .ok_or_else(|| need("--youngs-pa", "Young's modulus"))?;

    // Command-line values get the same physical checks as file fields.
    let c = Checker::new(Path::new("command line"));
    c.positive("--impact-speed-m-s", speed_m_s)?;
    c.within("--beta", a.beta, 0.0, 1.0)?;
    c.strictly_within("--phi", a.phi, 0.0, CLOSE_PACKING_3D)?;
    c.positive("--radius-m", radius_m)?;
    c.positive("--density-kg-m3", density)?;
    c.non_negative("--viscosity-pa-s", viscosity)?;
    c.non_negative("--surface-tension-n-m", sigma)?;
    c.positive("--youngs-pa", youngs)?;

    let n = ImpactNumbers::compute(radius_m, density, viscosity, sigma, speed_m_s, a.beta, a.phi, youngs);
    let mut warnings = Vec::new();
    let overlap_over_radius = n.hertz_peak_overlap_m / radius_m;
    if beyond_hertz_range(overlap_over_radius) {
        warnings.push(format!(
            "the peak overlap is {:.0} % of r_p, beyond the {:.0} % up to which the Hertz law holds: the contact \
             time and the time step extrapolate the law (a lower speed or a stiffer E keeps it in range)",
            100.0 * overlap_over_radius,
            100.0 * HERTZ_RANGE_OVERLAP_OVER_RADIUS
        ));
    }
    if a.json {
        let mut v = serde_json::to_value(&n)?;
        if let Some(o) = v.as_object_mut() {
            o.insert("particle".into(), a.particle.clone().into());
            o.insert("liquid".into(), a.liquid.clone().into());
            o.insert("warnings".into(), warnings.clone().into());
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let title_p = a.particle.as_deref().unwrap_or("particle");
    let title_l = a.liquid.as_deref().unwrap_or("liquid");
    println!(
        "{title_p} (r_p = {:.0} µm, ρ_p = {:.0} kg/m³) in {title_l} (μ = {} mPa·s, σ = {} mN/m) at U = {} m/s",
        radius_m * 1e6,
        density,
        fmt(viscosity * 1e3),
        fmt(sigma * 1e3),
        speed_m_s
    );
    println!();
    println!(
        "  particle Weber number      We_p = ρ_p r_p U²/σ         {:>12}   (splash onset ≈ 14 at high St)",
        fmt(n.particle_weber)
    );
    println!("  Stokes number              St   = (2/9) ρ_p r_p U/μ    {:>12}   (onset departs from We_p ≈ 14 below St ≈ 50)", fmt(n.stokes));
    println!("  wall Stokes number         St_w = St/β, β = {:<8}   {:>12}", a.beta, fmt(n.wall_stokes));
    println!("  St/U (label of a particle and liquid)        {:>12} s/m", fmt(n.stokes_per_speed_s_m));
    println!();
    println!("  bouncing bound at φ = {}:", a.phi);
    println!("    St ≲ 10 φ²/(1−φ)³   (the paper's appendix)     {:>12}", fmt(n.bounce_bound_stokes_paper));
    println!(
        "    St ≲ 10 φ/(1−φ)³    (per-particle Kozeny–Carman) {:>10}",
        fmt(n.bounce_bound_stokes_kozeny_carman)
    );
    println!();
    println!("  Hertz contact at E = {} MPa, two particles closing at U:", fmt(youngs / 1e6));
    println!(
        "    peak overlap δ_max                            {:>12} µm  ({:.2} % of r_p)",
        fmt(n.hertz_peak_overlap_m * 1e6),
        100.0 * n.hertz_peak_overlap_m / radius_m
    );
    println!(
        "    contact time t_c                              {:>12} µs",
        fmt(n.hertz_contact_time_s * 1e6)
    );
    println!(
        "  lubrication time constant m*/c at contact     {:>12} µs  (R_l = 0.01 r_p)",
        fmt(n.lubrication_time_constant_s * 1e6)
    );
    println!();
    println!("  time step:");
    println!(
        "    contacts ask for t_c/{DEFAULT_STEPS_PER_CONTACT}                       {:>12} µs",
        fmt(n.contact_time_step_s * 1e6)
    );
    println!(
        "    explicit lubrication needs < m/(12 c)         {:>12} µs",
        fmt(n.explicit_lubrication_dt_limit_s * 1e6)
    );
    if n.explicit_limiting_effect == "lubrication" {
        println!(
            "    an explicit scheme would be limited by lubrication, {:.0}× below the contact step;",
            n.contact_time_step_s / n.explicit_lubrication_dt_limit_s
        );
        println!("    splashlab treats lubrication implicitly, so the contact step is the one used.");
    } else {
        println!("    the contacts limit the step.");
    }
    if let Some(p) = &particle {
        if a.youngs_pa.is_none() && p.youngs_modulus_pa != youngs {
            let real = ImpactNumbers::compute(
                radius_m,
                density,
                viscosity,
                sigma,
                speed_m_s,
                a.beta,
                a.phi,
                p.youngs_modulus_pa,
            );
            println!(
                "  (at the real modulus of {}, {} GPa, t_c would be {} µs: the paper softens E to simulate)",
                p.material,
                fmt(p.youngs_modulus_pa / 1e9),
                fmt(real.hertz_contact_time_s * 1e6)
            );
        }
    }
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}

/// Four significant figures, without exponent where a person would not use one.
fn fmt(x: f64) -> String {
    splashlab::readable::sig(x, 4)
}
