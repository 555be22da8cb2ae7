//! The simulator at its default settings against an ODE of the same force law that this test
//! integrates itself (`tests/ode_reference`): one sphere onto the wall (St_w = 2, 3), two
//! spheres head-on (St = 3, 10) and a 2D disc onto the wall (cylinder law, St = 20, 30), each
//! within 1 % in the contact's restitution e where e ≥ 0.005. At St_w = 2 (the sphere reaches
//! the wall at half of U) that
//! needs the drag's switch-on at the cut-off located inside the step
//! (`Law::step_coefficient`) and a second-order drag (the stages of
//! `sim::integrate::drag_stages`).

mod ode_reference;

use ode_reference::{Case, Kind, DEFAULT_STEPS};

fn check(kind: Kind, stokes: f64) {
    let case = Case { kind, stokes };
    let reference = case.reference();
    let e = case.simulated(DEFAULT_STEPS);
    let error = (e - reference) / reference;
    println!("{} at St = {stokes}: e = {e:.6}, reference {reference:.6}, error {error:+.2e}", case.name());
    assert!(reference >= 0.005, "the case is meant to rebound: e = {reference}");
    assert!(error.abs() < 0.01, "{} at St = {stokes}: e = {e:.6} against {reference:.6}", case.name());
}

#[test]
fn sphere_onto_the_wall_at_half_speed() {
    check(Kind::Wall, 2.0);
}

#[test]
fn sphere_onto_the_wall() {
    check(Kind::Wall, 3.0);
}

#[test]
fn two_spheres_head_on() {
    check(Kind::Pair, 3.0);
    check(Kind::Pair, 10.0);
}

#[test]
fn disc_onto_the_wall() {
    check(Kind::Disc, 20.0);
    check(Kind::Disc, 30.0);
}
