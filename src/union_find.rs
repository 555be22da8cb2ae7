//! Union–find (disjoint sets) with path halving, shared by the pixel components of the video
//! analysis (`analysis::segment`) and the particle clusters of the splash rule (`sim::ejection`).
//! The smaller root always wins a union, so a set's label is its smallest member: labels follow
//! index (scan) order and do not depend on the order of the unions. Hand-written: twenty lines,
//! where the crates that have one (petgraph, disjoint-sets) would bring a dependency for it.

/// Disjoint sets over `0..n`.
#[derive(Debug, Clone)]
pub struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind { parent: (0..n).collect() }
    }

    /// The label of `i`'s set: its smallest member.
    pub fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }

    /// Join the sets of `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi] = lo;
        }
    }

    /// Every element's label.
    pub fn labels(mut self) -> Vec<usize> {
        (0..self.parent.len()).map(|i| self.find(i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_the_smallest_member_whatever_the_union_order() {
        let mut a = UnionFind::new(6);
        a.union(5, 3);
        a.union(3, 1);
        a.union(4, 2);
        let mut b = UnionFind::new(6);
        b.union(1, 3);
        b.union(2, 4);
        b.union(1, 5);
        assert_eq!(a.labels(), vec![0, 1, 2, 1, 2, 1]);
        assert_eq!(b.labels(), vec![0, 1, 2, 1, 2, 1]);
    }
}
