//! Cost of the capillary stage on a packed 3D drop of 3,000 P2-sized particles: one surface
//! detection, one capillary step between re-flags (bridge forces + new-bridge check), and one
//! ejection observation (of the particles, and of a side and a bottom view's projection). Divide by the particle count for the per-particle-step cost the
//! simulator's own benchmark adds to (`benches/sim.rs` once the core lands).

#[path = "../tests/capillary_util/mod.rs"]
mod capillary_util;

use capillary_util::{dense_packing, Shape};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use splashlab::sim::effects::capillary::{CapillaryEffect, CapillaryLaw, CapillarySettings};
use splashlab::sim::ejection::{EjectionRule, EjectionTracker};
use splashlab::sim::surface::{detect_surface, SurfaceDetection};
use splashlab::view::View;

const R: f64 = 138e-6;

fn capillary(c: &mut Criterion) {
    let p = dense_packing(3000, 3, Shape::Round { r: 1.0 }, 0.58, 0.1, 1);
    let pos: Vec<[f64; 3]> = p.positions.iter().map(|x| [x[0] * R, x[1] * R, x[2] * R]).collect();
    let radii: Vec<f64> = p.radii.iter().map(|r| r * R).collect();
    let n = pos.len() as u64;
    let mut group = c.benchmark_group("capillary_3000");
    group.throughput(Throughput::Elements(n));
    group.bench_function("surface_detection", |b| {
        b.iter(|| detect_surface(&pos, &radii, 3, &SurfaceDetection::default()))
    });
    let settings = CapillarySettings {
        surface: SurfaceDetection { reflag_interval_steps: usize::MAX, ..SurfaceDetection::default() },
        ..CapillarySettings::default()
    };
    let mut fx = CapillaryEffect::new(CapillaryLaw::default(), settings, &pos, &radii, 3);
    let mut forces = vec![[0.0; 3]; pos.len()];
    group.bench_function("bridge_step", |b| b.iter(|| fx.step(&pos, &radii, 3, &mut forces)));
    let vel = vec![[0.0, 0.0, -1.0]; pos.len()];
    let mut tracker = EjectionTracker::new(pos.len(), 3, EjectionRule::default());
    group.bench_function("ejection_observe", |b| b.iter(|| tracker.observe(0.0, &pos, &vel, &radii)));
    // The same rule on a camera's projection (run.rs observes a side and a bottom view beside
    // the particles at every timeseries row).
    for view in [View::Side, View::Bottom] {
        let mut projected = EjectionTracker::projected(pos.len(), EjectionRule::default(), view);
        group.bench_function(format!("ejection_observe_projected_{view:?}").to_lowercase(), |b| {
            b.iter(|| projected.observe(0.0, &pos, &vel, &radii))
        });
    }
    group.finish();
}

criterion_group!(benches, capillary);
criterion_main!(benches);
