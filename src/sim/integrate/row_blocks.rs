//! Threaded pair passes that keep the serial bits, by blocks of rows.
//!
//! A serial pass over the half rows adds each pair's value to i and subtracts it from its
//! partner j > i as it goes, so particle p's sum is a fold, in row order, over the rows i < p
//! that hold p and then p's own row. Cut the rows into contiguous blocks, one per thread: a
//! block's thread makes that fold for its own particles if each starts from what the earlier
//! blocks' rows gave it, in their order. Those come from the pairs that cross from an earlier
//! block into this one, which are few: the particles are in cell order (z-major slabs of the
//! packed drop), so only pairs near a block's faces cross (3–5 % of `dry-3d`'s at 9,498
//! particles, on two blocks). So each block's thread first takes its incoming crossing pairs in
//! row order, then its own rows, scattering to its own particles only (a pair that crosses out
//! counts in its row's own sum and leaves its partner to the partner's block). Each particle's
//! sum is then the serial fold: the same bits as one thread, for any number of blocks, and the
//! threads never wait on each other (a crossing pair's value is computed by both blocks).
//!
//! Writing every pair's value to a buffer and gathering each particle's sum over its full row in
//! the serial order would give the same bits at twice the memory traffic, which on two cores
//! costs about what the second core saves (`docs/performance.md`).

use super::pair_cache::PairCache;
use crate::sim::neighbours::NeighbourList;
use crate::sim::team;
use std::ops::Range;

/// Per block, the pairs that cross into it: (row, pair number), in row order.
pub(super) type Crossing = Vec<(u32, u32)>;

/// The crossing pairs of the one block of a serial pass: none.
static NO_CROSSING: [Crossing; 1] = [Vec::new()];

/// The rows of one list cut into blocks, and the pairs that cross from a block into a later one.
#[derive(Debug, Default)]
pub(super) struct RowBlocks {
    /// Block b holds the rows `bounds[b]..bounds[b + 1]`.
    bounds: Vec<usize>,
    /// The half list's pairs that cross into each block, (row, pair number), in row order.
    pub crossing_pairs: Vec<Vec<(u32, u32)>>,
    /// The contact rows' pairs that cross into each block, (row, index into
    /// `PairCache::contact`), in row order.
    pub crossing_contacts: Vec<Vec<(u32, u32)>>,
    /// The list build and the block count these belong to.
    key: (u64, usize),
}

impl RowBlocks {
    /// Cut the rows of the list `nl` (whose pair constants are `pairs`) into `blocks` blocks of
    /// about as many half pairs each, unless already cut so.
    pub fn update(&mut self, nl: &NeighbourList, pairs: &PairCache, blocks: usize) {
        if self.key == (pairs.build, blocks) && !self.bounds.is_empty() {
            return;
        }
        self.key = (pairs.build, blocks);
        let n = nl.half_start.len().saturating_sub(1);
        let total = nl.pairs();
        self.bounds.clear();
        self.bounds.push(0);
        for b in 1..blocks {
            let target = (total * b / blocks) as u32;
            let cut = nl.half_start[..n].partition_point(|&s| s < target).max(*self.bounds.last().unwrap());
            self.bounds.push(cut);
        }
        self.bounds.push(n);
        self.crossing_pairs.iter_mut().for_each(Vec::clear);
        self.crossing_pairs.resize_with(blocks, Vec::new);
        self.crossing_contacts.iter_mut().for_each(Vec::clear);
        self.crossing_contacts.resize_with(blocks, Vec::new);
        let block_of = |j: usize| self.bounds.partition_point(|&b| b <= j) - 1;
        for b in 0..blocks {
            let rows = self.block(b);
            for i in rows.clone() {
                for k in nl.half_start[i] as usize..nl.half_start[i + 1] as usize {
                    let j = nl.half_index[k] as usize;
                    if j >= rows.end {
                        self.crossing_pairs[block_of(j)].push((i as u32, k as u32));
                    }
                }
                let contacts = pairs.contact_start[i] as usize..pairs.contact_start[i + 1] as usize;
                for (e, c) in contacts.clone().zip(&pairs.contact[contacts]) {
                    if c.j as usize >= rows.end {
                        self.crossing_contacts[block_of(c.j as usize)].push((i as u32, e as u32));
                    }
                }
            }
        }
    }

    /// The rows a pass over the half list takes by blocks, and the pairs that cross into each:
    /// threaded, one block per thread of the calling team (cut for the list `nl` unless it
    /// already is); serially, one block of all `n` rows and no crossing pairs.
    pub fn for_pass(
        &mut self,
        par: bool,
        nl: &NeighbourList,
        pairs: &PairCache,
        n: usize,
    ) -> (Vec<Range<usize>>, &[Crossing]) {
        if !par {
            return (std::iter::once(0..n).collect(), &NO_CROSSING);
        }
        self.update(nl, pairs, team::threads());
        ((0..self.len()).map(|b| self.block(b)).collect(), &self.crossing_pairs)
    }

    /// The number of blocks.
    pub fn len(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The rows of block b.
    pub fn block(&self, b: usize) -> Range<usize> {
        self.bounds[b]..self.bounds[b + 1]
    }

    /// A per-particle slice cut into the blocks' parts, each with its rows.
    pub fn split<'a, T>(&self, s: &'a mut [T]) -> Vec<(Range<usize>, &'a mut [T])> {
        let ranges: Vec<Range<usize>> = (0..self.len()).map(|b| self.block(b)).collect();
        ranges.iter().cloned().zip(blocks_of(&ranges, s)).collect()
    }
}

/// A per-particle slice cut at the blocks `ranges` (contiguous, from 0); an empty slice (the
/// array of an effect that is off) into empty parts.
pub(super) fn blocks_of<'a, T>(ranges: &[Range<usize>], mut s: &'a mut [T]) -> Vec<&'a mut [T]> {
    let empty = s.is_empty();
    ranges
        .iter()
        .map(|rows| {
            let (head, tail) = std::mem::take(&mut s).split_at_mut(if empty { 0 } else { rows.len() });
            s = tail;
            head
        })
        .collect()
}
