//! Disjoint sets over `0..n`, for grouping: edges whose subdivisions are tied together
//! (the mesh), faces into surfaces and the pieces of a split face into regions (the
//! scene).

use std::collections::HashMap;

/// Disjoint sets of `0..n` with path halving; a union keeps the smaller root.
pub(crate) struct UnionFind(Vec<u32>);

impl UnionFind {
    /// `n` singletons.
    pub(crate) fn new(n: usize) -> Self {
        UnionFind((0..n as u32).collect())
    }

    /// The root of `x`'s set.
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[x as usize];
            self.0[x as usize] = self.0[p as usize];
            x = p;
        }
        x
    }

    /// Join the sets of `a` and `b`.
    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a.max(b) as usize] = a.min(b);
        }
    }

    /// A dense label per element, numbered in order of first appearance, and the number
    /// of sets.
    pub(crate) fn labels(&mut self) -> (Vec<u32>, usize) {
        let mut ids: HashMap<u32, u32> = HashMap::new();
        let labels = (0..self.0.len() as u32)
            .map(|i| {
                let r = self.find(i);
                let next = ids.len() as u32;
                *ids.entry(r).or_insert(next)
            })
            .collect();
        (labels, ids.len())
    }
}
