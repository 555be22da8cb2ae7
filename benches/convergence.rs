//! The restitution of one sphere onto the wall, of two spheres head-on and of a 2D disc onto the
//! wall through liquid, by the simulator's default drag scheme at 20–640 steps per contact,
//! against the same force law's ODE integrated by RK4 at 1/400 of the default step
//! (`tests/ode_reference`). Prints e, its relative error and the observed order
//! log2(err(n)/err(2n)) per halving of the step. `cargo bench --bench convergence`.

#[path = "../tests/ode_reference/mod.rs"]
mod ode_reference;

use ode_reference::{Case, Kind};

fn main() {
    let steps = [20.0, 40.0, 80.0, 160.0, 320.0, 640.0];
    let cases = [
        Case { kind: Kind::Wall, stokes: 1.0 },
        Case { kind: Kind::Wall, stokes: 1.05 },
        Case { kind: Kind::Wall, stokes: 2.0 },
        Case { kind: Kind::Wall, stokes: 3.0 },
        Case { kind: Kind::Wall, stokes: 10.0 },
        Case { kind: Kind::Pair, stokes: 3.0 },
        Case { kind: Kind::Pair, stokes: 10.0 },
        Case { kind: Kind::Disc, stokes: 10.0 },
        Case { kind: Kind::Disc, stokes: 20.0 },
        Case { kind: Kind::Disc, stokes: 30.0 },
    ];
    println!(
        "restitution e against steps per contact (default settings; 40 is the default step), \
         reference: RK4 of the same law at 1/400 of the default step"
    );
    for case in &cases {
        let reference = case.reference();
        println!(
            "\n{} at St = {} (μ = {:.4} Pa·s): reference e = {reference:.7}",
            case.name(),
            case.stokes,
            case.mu()
        );
        println!("{:>8} {:>11} {:>11} {:>7}", "steps", "e", "rel. error", "order");
        let mut last: Option<f64> = None;
        for &n in &steps {
            let e = case.simulated(n);
            let err = e - reference;
            let order = last.map_or(String::new(), |l| format!("{:.2}", (l.abs() / err.abs()).log2()));
            println!("{n:>8} {e:>11.7} {:>+11.2e} {order:>7}", err / reference.max(1e-300));
            last = Some(err);
        }
    }
}
