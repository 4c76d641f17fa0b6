//! Arches from the supports recorded at rest (model.md, "Observables").
//!
//! The directed support graph S has an edge i -> j for each grain j supporting grain i
//! (walls are not nodes). The mutual-stability graph M joins i and j when j supports i and
//! i supports j. An arch is a connected component of M with two grains or more; its size is
//! its number of grains (Pugnaloni, Valluzzi & Valluzzi, Phys. Rev. E 73, 051302, 2006).
//! Arches are counted over the whole bed; base grains, which have no supports, are never in
//! one.

use crate::bed::{Bed, Owner};
use crate::grain::Grain;
use petgraph::graph::{DiGraph, UnGraph};
use petgraph::unionfind::UnionFind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The support graph S: node k is grain k; an edge i -> j when j supports i.
pub fn support_graph(supports: &[Vec<usize>]) -> DiGraph<(), ()> {
    let mut g = DiGraph::with_capacity(supports.len(), 2 * supports.len());
    for _ in supports {
        g.add_node(());
    }
    for (i, sup) in supports.iter().enumerate() {
        for &j in sup {
            g.add_edge((i as u32).into(), (j as u32).into(), ());
        }
    }
    g
}

/// The mutual-stability graph M: an edge i - j when each supports the other.
pub fn mutual_graph(s: &DiGraph<(), ()>) -> UnGraph<(), ()> {
    let mut m = UnGraph::with_capacity(s.node_count(), 0);
    for _ in 0..s.node_count() {
        m.add_node(());
    }
    for e in s.edge_indices() {
        let (a, b) = s.edge_endpoints(e).expect("edge exists");
        if a < b && s.contains_edge(b, a) {
            m.add_edge(a, b, ());
        }
    }
    m
}

/// Arches and the pairs of mutually stable grains joining them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArchSet {
    /// Each arch's grain ids, ascending; arches ordered by their smallest id.
    pub arches: Vec<Vec<usize>>,
    /// Mutually stable pairs (i < j), ascending.
    pub pairs: Vec<(usize, usize)>,
}

/// Per-configuration arch statistics.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArchStats {
    /// Number of arches.
    pub arches: usize,
    /// Fraction of the mobile grains that belong to an arch.
    pub arch_fraction: f64,
    /// Mean arch size (grains); `None` without arches.
    pub mean_arch_size: Option<f64>,
    /// Largest arch size (0 without arches).
    pub max_arch_size: usize,
    /// Histogram: arch size -> number of arches of that size.
    pub arch_sizes: BTreeMap<usize, usize>,
}

/// Finds the arches of a configuration given every grain's supporting grains.
pub fn find_arches(supports: &[Vec<usize>]) -> ArchSet {
    let m = mutual_graph(&support_graph(supports));
    let mut uf = UnionFind::<usize>::new(supports.len());
    let mut pairs = Vec::new();
    for e in m.edge_indices() {
        let (a, b) = m.edge_endpoints(e).expect("edge exists");
        let (a, b) = (a.index(), b.index());
        uf.union(a, b);
        pairs.push((a.min(b), a.max(b)));
    }
    pairs.sort_unstable();
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &(a, b) in &pairs {
        for k in [a, b] {
            groups.entry(uf.find(k)).or_default().push(k);
        }
    }
    let mut arches: Vec<Vec<usize>> = groups
        .into_values()
        .map(|mut v| {
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    arches.sort_unstable_by_key(|a| a[0]);
    ArchSet { arches, pairs }
}

/// Arch statistics of `set` among `mobile` mobile grains.
pub fn arch_stats(set: &ArchSet, mobile: usize) -> ArchStats {
    let mut hist = BTreeMap::new();
    for a in &set.arches {
        *hist.entry(a.len()).or_insert(0) += 1;
    }
    let in_arches: usize = set.arches.iter().map(Vec::len).sum();
    let n = set.arches.len();
    ArchStats {
        arches: n,
        arch_fraction: if mobile > 0 {
            in_arches as f64 / mobile as f64
        } else {
            0.0
        },
        mean_arch_size: (n > 0).then(|| in_arches as f64 / n as f64),
        max_arch_size: set.arches.iter().map(Vec::len).max().unwrap_or(0),
        arch_sizes: hist,
    }
}

/// The supporting grains of every grain of a bed (walls dropped).
pub fn grain_supports<G: Grain>(bed: &Bed<G>) -> Vec<Vec<usize>> {
    (0..bed.len())
        .map(|i| {
            bed.supports(i)
                .iter()
                .filter_map(|o| match o {
                    Owner::Grain(j) => Some(*j),
                    _ => None,
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_leaning_grains_make_one_arch() {
        // 0, 1: base; 2 and 3 lean on each other over the gap, each also on a base grain.
        let sup = vec![vec![], vec![], vec![0, 3], vec![2, 1]];
        let set = find_arches(&sup);
        assert_eq!(set.arches, vec![vec![2, 3]]);
        assert_eq!(set.pairs, vec![(2, 3)]);
        let st = arch_stats(&set, 2);
        assert_eq!((st.arches, st.max_arch_size), (1, 2));
        assert_eq!(st.arch_fraction, 1.0);
        assert_eq!(st.mean_arch_size, Some(2.0));
    }

    #[test]
    fn a_chain_of_three_is_one_arch_of_three() {
        let sup = vec![vec![], vec![], vec![0, 3], vec![2, 4], vec![3, 1]];
        let set = find_arches(&sup);
        assert_eq!(set.arches, vec![vec![2, 3, 4]]);
        assert_eq!(set.pairs, vec![(2, 3), (3, 4)]);
        assert_eq!(arch_stats(&set, 3).arch_sizes.get(&3), Some(&1));
    }

    #[test]
    fn one_way_support_and_single_supports_make_no_arch() {
        // 2 rests on 0 and 1; 3 rests on a face of 2 (single support); 4 on 3 and a wall.
        let sup = vec![vec![], vec![], vec![0, 1], vec![2], vec![3]];
        let set = find_arches(&sup);
        assert!(set.arches.is_empty());
        let st = arch_stats(&set, 3);
        assert_eq!(
            (st.arches, st.max_arch_size, st.mean_arch_size),
            (0, 0, None)
        );
        assert_eq!(st.arch_fraction, 0.0);
    }

    #[test]
    fn two_separate_arches_are_counted_apart() {
        let sup = vec![vec![], vec![2], vec![1, 0], vec![4], vec![3], vec![0]];
        // 1 <-> 2 mutual, 3 <-> 4 mutual.
        let set = find_arches(&sup);
        assert_eq!(set.arches, vec![vec![1, 2], vec![3, 4]]);
        assert_eq!(arch_stats(&set, 5).arch_sizes.get(&2), Some(&2));
    }
}
