//! Order statistics of whole frames in parallel: the k-th smallest of many values, exactly the
//! value a serial `select_nth_unstable_by(k, f32::total_cmp)` puts at k, on any thread count.
//!
//! The values are counted into buckets by the top bits of a key that orders them as
//! `f32::total_cmp` does (counts add exactly, so in any grouping); only the bucket holding the
//! k-th value is then searched.

use rayon::prelude::*;

/// Fewer values than this are selected serially: dispatch would cost more than it saves.
const SERIAL_BELOW: usize = 1 << 15;
/// The buckets: the key's top 16 bits (sign, exponent and 7 bits of the mantissa).
const BUCKET_SHIFT: u32 = 16;
const BUCKETS: usize = 1 << (32 - BUCKET_SHIFT);
/// Values per parallel task.
const VALUES_PER_TASK: usize = 1 << 15;

/// An unsigned key whose order is `f32::total_cmp`'s.
fn key(x: f32) -> u32 {
    let b = x.to_bits() as i32;
    // total_cmp's own transform (negative values' bits but the sign flipped), then the sign
    // bit flipped so that unsigned order matches signed.
    ((b ^ (((b >> 31) as u32) >> 1) as i32) as u32) ^ 0x8000_0000
}

/// The `k`-th smallest of `v` (0-based) in the order of `f32::total_cmp`.
pub fn nth_smallest(v: &[f32], k: usize) -> f32 {
    assert!(k < v.len(), "rank {k} of {} values", v.len());
    if v.len() < SERIAL_BELOW || v.len() > u32::MAX as usize {
        let mut c = v.to_vec();
        return *c.select_nth_unstable_by(k, f32::total_cmp).1;
    }
    // One task per thread (each zeroes a table of its own), at least VALUES_PER_TASK values.
    let per_task = v.len().div_ceil(rayon::current_num_threads().max(1)).max(VALUES_PER_TASK);
    let counts = v
        .par_chunks(per_task)
        .fold(
            || vec![0u32; BUCKETS],
            |mut h, c| {
                for &x in c {
                    h[(key(x) >> BUCKET_SHIFT) as usize] += 1;
                }
                h
            },
        )
        .reduce(
            || vec![0u32; BUCKETS],
            |mut a, b| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                a
            },
        );
    let mut below = 0usize;
    let mut bucket = 0u32;
    for (b, &c) in counts.iter().enumerate() {
        if below + c as usize > k {
            bucket = b as u32;
            break;
        }
        below += c as usize;
    }
    let mut inside: Vec<f32> = v.par_iter().copied().filter(|&x| key(x) >> BUCKET_SHIFT == bucket).collect();
    *inside.select_nth_unstable_by(k - below, f32::total_cmp).1
}

/// The median absolute deviation from the median of `v` (each median the value at rank
/// ⌊len/2⌋). `v` must not be empty; it is left holding the absolute deviations.
pub fn median_abs_deviation(v: &mut [f32]) -> f32 {
    let mid = v.len() / 2;
    let med = nth_smallest(v, mid);
    v.par_iter_mut().for_each(|x| *x = (*x - med).abs());
    nth_smallest(v, mid)
}

/// 1.4826 × the median absolute deviation: a standard deviation robust to the few values an
/// object adds; 0 for no values.
pub fn mad_sigma(v: &mut [f32]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    1.4826 * median_abs_deviation(v) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The serial selection's value for every kind of input: ties, signed zeros, negative
    /// values, infinities, NaN, values all in one bucket, sizes around the serial cut.
    #[test]
    fn the_same_value_as_a_serial_select() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let specials = [0.0f32, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1e-40, -1e-40];
        for (trial, len) in
            [100usize, SERIAL_BELOW - 1, SERIAL_BELOW, 70_001, 262_144].into_iter().enumerate()
        {
            let sets: Vec<Vec<f32>> = vec![
                (0..len).map(|_| rng.random_range(-1.0..1.0f32)).collect(),
                (0..len).map(|_| rng.random_range(0..7) as f32 * 0.25).collect(),
                (0..len).map(|_| 1.0 + rng.random_range(0..100) as f32 * 1e-7).collect(),
                (0..len)
                    .map(|i| {
                        if i % 5 == 0 {
                            specials[rng.random_range(0..specials.len())]
                        } else {
                            rng.random()
                        }
                    })
                    .collect(),
            ];
            for v in sets {
                for k in [0, len / 3, len / 2, len - 1] {
                    let mut c = v.clone();
                    let want = *c.select_nth_unstable_by(k, f32::total_cmp).1;
                    let got = nth_smallest(&v, k);
                    assert_eq!(got.to_bits(), want.to_bits(), "trial {trial}, len {len}, k {k}");
                }
            }
        }
    }
}
