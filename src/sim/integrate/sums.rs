//! Loops over particles with the same bits on any thread count: per-particle updates, and sums
//! taken in fixed chunks of `SUM_CHUNK` added in order (on several threads one part per thread,
//! each chunk's terms still added in index order: `part_sums.rs`).

use super::part_sums::{self, PartSums};
use super::V3;
use crate::sim::team;

/// Parallel tasks work on at least this many particles (or list rows).
pub(super) const MIN_LEN: usize = 256;

/// Sums over particles are taken in chunks of this size, then added in order.
pub(super) const SUM_CHUNK: usize = 1024;

/// `f(i, &mut out[i])` for every i, in parallel or not.
#[inline]
pub(super) fn each<T: Send>(par: bool, out: &mut [T], f: impl Fn(usize, &mut T) + Sync + Send) {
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
pub(super) fn each2<T: Send, U: Send>(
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
pub(super) fn sum(par: bool, n: usize, f: impl Fn(usize) -> f64 + Sync + Send) -> f64 {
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
pub(super) fn sum2_each<T: Send>(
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
pub(super) fn sum2_each2<T: Send, U: Send>(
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
pub(super) fn sum2_each3<T: Send, U: Send, W: Send>(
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

pub(super) fn dot(par: bool, a: &[V3], b: &[V3]) -> f64 {
    sum(par, a.len(), |i| a[i].dot(&b[i]))
}
