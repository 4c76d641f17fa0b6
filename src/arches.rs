//! Arches from the supports recorded at rest (model.md, "Observables").
//!
//! The directed support graph S has an edge i -> j for each grain j supporting grain i
//! (walls are not nodes). The mutual-stability graph M joins i and j when j supports i and
//! i supports j. An arch is a connected component of M with two grains or more; its size is
//! its number of grains (Pugnaloni, Valluzzi & Valluzzi, Phys. Rev. E 73, 051302, 2006).
//! Arches are counted over the whole bed; base grains, which have no supports, are never in
//! one.
//!
//! The geometry of an arch ([`ArchShape`], lengths in mean diameters): its **span** is the
//! horizontal extent of the support points of its grains (every contact point at which a
//! member rests on one of its recorded supports: another member, a grain outside the arch,
//! a wall), so it reaches from the arch's outer footings; its **height** is the vertical
//! extent of its members' centres; its **density** is its number of grains per unit span.

use crate::bed::{Bed, Owner};
use crate::geom::Vec2;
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

/// Width (diameters) of the bins of the arch span distribution.
pub const SPAN_BIN: f64 = 0.5;
/// Width (diameters) of the bins of the arch height distribution.
pub const HEIGHT_BIN: f64 = 0.25;
/// Width (grains per diameter) of the bins of the distribution of grains per unit span.
pub const DENSITY_BIN: f64 = 0.1;

/// Bins per distribution: the last bin holds every value beyond it.
pub const MAX_BINS: u32 = 4096;

/// The geometry of one arch (lengths in mean diameters; see the module's text).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArchShape {
    /// Number of grains.
    pub size: usize,
    /// Horizontal extent of the members' support points (diameters).
    pub span: f64,
    /// Vertical extent of the members' centres (diameters).
    pub height: f64,
}

impl ArchShape {
    /// Grains per unit span (per diameter); `None` for an arch of no span.
    pub fn density(&self) -> Option<f64> {
        (self.span > 0.0).then(|| self.size as f64 / self.span)
    }
}

/// The points (world frame, diameters) at which grain `i` touches its recorded supports,
/// computed from the two bodies' poses; a recorded support no longer within the contact
/// tolerance gives none.
pub fn support_points<G: Grain>(bed: &Bed<G>, i: usize) -> Vec<Vec2> {
    let g = bed.grain(i);
    let tol = bed.tol();
    bed.supports(i)
        .iter()
        .filter_map(|o| match *o {
            Owner::Grain(j) => g.contact(bed.grain(j), tol),
            wall => g.contact_boundary(wall.boundary(bed.width())?, tol),
        })
        .flat_map(|c| c.support_points().collect::<Vec<_>>())
        .collect()
}

/// The geometry of each arch of `set` in `bed`, in the order of `set.arches`. An arch whose
/// members touch none of their supports (not a configuration at rest) spans its members'
/// centres.
pub fn arch_shapes<G: Grain>(bed: &Bed<G>, set: &ArchSet) -> Vec<ArchShape> {
    let extent = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
        if hi >= lo { hi - lo } else { 0.0 }
    };
    set.arches
        .iter()
        .map(|members| {
            let mut xs: Vec<f64> = members
                .iter()
                .flat_map(|&i| support_points(bed, i))
                .map(|p| p.x)
                .collect();
            if xs.is_empty() {
                xs = members.iter().map(|&i| bed.grain(i).pose().x).collect();
            }
            ArchShape {
                size: members.len(),
                span: extent(&mut xs.into_iter()),
                height: extent(&mut members.iter().map(|&i| bed.grain(i).pose().y)),
            }
        })
        .collect()
}

/// Means over the arches of one configuration: span, height (diameters) and grains per
/// unit span (per diameter, over the arches of non-zero span); `None` without arches.
pub fn mean_geometry(shapes: &[ArchShape]) -> (Option<f64>, Option<f64>, Option<f64>) {
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    (
        mean(shapes.iter().map(|a| a.span).collect()),
        mean(shapes.iter().map(|a| a.height).collect()),
        mean(shapes.iter().filter_map(ArchShape::density).collect()),
    )
}

/// One configuration's arches counted in bins of span, height and grains per unit span
/// (bin `k` holds values in `[k b, (k + 1) b)` for the bin widths [`SPAN_BIN`],
/// [`HEIGHT_BIN`], [`DENSITY_BIN`]; values beyond [`MAX_BINS`] bins in the last).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArchBins {
    /// Span bin -> arches.
    pub span: BTreeMap<u32, u32>,
    /// Height bin -> arches.
    pub height: BTreeMap<u32, u32>,
    /// Grains-per-span bin -> arches.
    pub density: BTreeMap<u32, u32>,
}

impl ArchBins {
    /// Bins the arches `shapes`.
    pub fn of(shapes: &[ArchShape]) -> ArchBins {
        let bin = |v: f64, w: f64| (v / w).floor().clamp(0.0, f64::from(MAX_BINS - 1)) as u32;
        let mut b = ArchBins::default();
        for a in shapes {
            *b.span.entry(bin(a.span, SPAN_BIN)).or_insert(0) += 1;
            *b.height.entry(bin(a.height, HEIGHT_BIN)).or_insert(0) += 1;
            if let Some(d) = a.density() {
                *b.density.entry(bin(d, DENSITY_BIN)).or_insert(0) += 1;
            }
        }
        b
    }
}

/// A distribution over configurations: the mean number of arches per configuration in each
/// bin of width `bin` (`counts[k]` for values in `[k bin, (k + 1) bin)`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// Bin width (diameters for span and height, grains per diameter for the density).
    pub bin: f64,
    /// Mean arches per configuration in each bin, from bin 0 to the last non-empty one.
    pub counts: Vec<f64>,
}

/// The distributions of arch span, height and grains per unit span over configurations
/// (`summary.json`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArchGeometry {
    /// Arch span (diameters).
    pub span: Distribution,
    /// Arch height (diameters).
    pub height: Distribution,
    /// Grains per unit span (per diameter).
    pub grains_per_span: Distribution,
}

impl ArchGeometry {
    /// The distributions over the configurations whose bins are `configs`; `None` for none.
    pub fn over<'a>(configs: impl ExactSizeIterator<Item = &'a ArchBins>) -> Option<Self> {
        let n = configs.len();
        if n == 0 {
            return None;
        }
        let mut sums: [BTreeMap<u32, u64>; 3] = Default::default();
        for c in configs {
            for (sum, h) in sums.iter_mut().zip([&c.span, &c.height, &c.density]) {
                for (&k, &v) in h {
                    *sum.entry(k).or_insert(0) += u64::from(v);
                }
            }
        }
        let dist = |sum: &BTreeMap<u32, u64>, bin: f64| {
            let len = sum.keys().next_back().map_or(0, |&k| k as usize + 1);
            let mut counts = vec![0.0; len];
            for (&k, &v) in sum {
                counts[k as usize] = v as f64 / n as f64;
            }
            Distribution { bin, counts }
        };
        Some(ArchGeometry {
            span: dist(&sums[0], SPAN_BIN),
            height: dist(&sums[1], HEIGHT_BIN),
            grains_per_span: dist(&sums[2], DENSITY_BIN),
        })
    }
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
