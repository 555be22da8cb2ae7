//! Threaded sums over particles with the serial bits, split one part per thread.
//!
//! A sum over particles is taken in fixed chunks of `SUM_CHUNK` (each chunk's terms added in
//! index order from 0, then the chunks' sums in order), so that it does not depend on how the
//! work is split. Handing whole chunks to threads balances badly at the paper's drop size:
//! 2,873 particles make three chunks, one thread takes two, and the other waits (and the chunks
//! do not fall where the pair passes' blocks do, so a pass's particles were the other core's in
//! the pass before). Here each thread takes one contiguous part cut like every other pass over
//! particles (`team::split_aligned`), folds the chunks that begin in its part, and keeps the
//! terms before its first chunk boundary one by one: they continue a chunk that an earlier part
//! began, and are added to it afterwards in order. Every chunk's sum is then the serial fold.
//! (The kicks' dashpot work keeps whole chunks: cut like this, a dry drop's kicks lost more to
//! reading forces the other core had written than the balance gained; see `kick_work`.)

use super::sums::SUM_CHUNK;

/// One part's share of a chunked sum of K columns.
pub(super) struct PartSums<const K: usize> {
    /// The terms before the part's first chunk boundary, in order.
    head: Vec<[f64; K]>,
    /// The sums of the chunks that begin in the part (the last may go on in the next part).
    chunks: Vec<[f64; K]>,
}

impl<const K: usize> PartSums<K> {
    /// The terms `term(m)` of the particles `start + m`, m in 0..`len`, taken in order.
    #[inline]
    pub fn fold(start: usize, len: usize, mut term: impl FnMut(usize) -> [f64; K]) -> Self {
        let end = start + len;
        let boundary = start.next_multiple_of(SUM_CHUNK).min(end);
        let head = (0..boundary - start).map(&mut term).collect();
        let mut chunks = Vec::with_capacity((end - boundary).div_ceil(SUM_CHUNK));
        let mut lo = boundary;
        while lo < end {
            let hi = (lo + SUM_CHUNK).min(end);
            let mut s = [0.0; K];
            for m in lo - start..hi - start {
                let t = term(m);
                for k in 0..K {
                    s[k] += t[k];
                }
            }
            chunks.push(s);
            lo = hi;
        }
        PartSums { head, chunks }
    }
}

/// The sums of `parts` (consecutive, from particle 0): each chunk's terms in index order, then
/// the chunks in order, as one thread would add them.
pub(super) fn total<const K: usize>(parts: Vec<PartSums<K>>) -> [f64; K] {
    let mut sums: Vec<[f64; K]> = Vec::new();
    for part in parts {
        if let Some(open) = sums.last_mut() {
            for t in &part.head {
                for k in 0..K {
                    open[k] += t[k];
                }
            }
        } else {
            debug_assert!(part.head.is_empty(), "the first part starts a chunk");
        }
        sums.extend(part.chunks);
    }
    let mut out = [0.0; K];
    for s in &sums {
        for k in 0..K {
            out[k] += s[k];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The serial chunked sum, written out.
    fn serial(terms: &[f64]) -> f64 {
        terms.chunks(SUM_CHUNK).map(|c| c.iter().fold(0.0, |s, t| s + t)).fold(0.0, |a, b| a + b)
    }

    #[test]
    fn any_cut_into_parts_gives_the_serial_bits() {
        // Terms whose sum depends on the order (magnitudes over 30 decades, both signs).
        let n = 3 * SUM_CHUNK + 517;
        let terms: Vec<f64> = (0..n)
            .map(|i| ((i * 7919) % 61) as f64 - 30.0)
            .map(|e| (e * 1.1).exp() * (e.sin() + 0.3))
            .collect();
        let want = serial(&terms);
        for cuts in [vec![], vec![1], vec![1436], vec![SUM_CHUNK], vec![700, 800], vec![5, 1500, 1501, 3000]]
        {
            let mut bounds = vec![0];
            bounds.extend(&cuts);
            bounds.push(n);
            let parts = bounds
                .windows(2)
                .map(|w| PartSums::<1>::fold(w[0], w[1] - w[0], |m| [terms[w[0] + m]]))
                .collect();
            assert_eq!(total(parts)[0].to_bits(), want.to_bits(), "cut at {cuts:?}");
        }
        // And the order matters for these terms, or the test would prove nothing.
        assert_ne!(terms.iter().fold(0.0, |s, t| s + t).to_bits(), want.to_bits());
    }
}
