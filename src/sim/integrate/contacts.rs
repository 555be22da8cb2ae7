//! The contact pass: the Hertz contacts (with the dry-limit dashpot if on), the wall and gravity,
//! no drag; each pair once, threaded by blocks of rows (`row_blocks.rs`) with the serial bits.

use super::pair_cache::{ContactConst, PairCache};
use super::{Simulation, V3};
use crate::sim::effects::gravity::wall_and_weight;
use crate::sim::effects::hertz::touching_force;
use crate::sim::team;

/// The normal force of a particle pair (on i, along d = x_i − x_j) and its dashpot's share
/// (with the dry-limit dashpot if `DAMPED`, else zero), or `None` beyond contact. The velocities
/// are read only when damped.
#[inline(always)]
pub(super) fn contact<const DAMPED: bool>(
    xi: &V3,
    vi: &V3,
    xj: &V3,
    vj: &V3,
    c: &ContactConst,
) -> Option<(V3, V3)> {
    let d = xi - xj;
    let dist2 = d.norm_squared();
    let sum_radius = c.sum_radius_m;
    if dist2 >= sum_radius * sum_radius {
        return None;
    }
    Some(touching_force::<DAMPED>(d, dist2, vi - vj, sum_radius, c.stiffness, c.dashpot))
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
pub(super) fn pair_rows<const DAMPED: bool, const BLOCKED: bool>(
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
pub(super) fn crossing_contacts<const DAMPED: bool>(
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
pub(super) fn serial_wall_pass<const DAMPED: bool>(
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

impl Simulation {
    /// The contacts, the wall and gravity (no drag); threaded by blocks of rows
    /// (`row_blocks.rs`), the same bits.
    pub(super) fn contact_pass(&mut self) {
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
}
