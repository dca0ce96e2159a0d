//! obvhs's binary build with its reinsertion pass run on every worker of the current rayon
//! pool, and a tree that does not depend on how many there are.
//!
//! The pipeline is obvhs's `build_bvh2` (PLOC, reinsertion, leaf collapse, reinsertion again),
//! whose reinsertion is single-threaded without obvhs's `parallel` feature, and that feature
//! would also make PLOC parallel at a cost on one thread. Reinsertion is Meister and Bittner's
//! "Parallel Reinsertion for Bounding Volume Hierarchy Optimization" (2018): each batch finds
//! the best new place of many nodes independently (a read-only search, obvhs's
//! `find_reinsertion`), then applies the non-conflicting moves in order of gain. The search
//! is what runs in parallel here; the candidate order and the moves are decided by total
//! orders (ties broken by node id), so one thread and many build the same tree.

use obvhs::{
    aabb::Aabb,
    bvh2::{
        leaf_collapser::collapse,
        node::Bvh2Node,
        reinsertion::{find_reinsertion, reinsert_node, Reinsertion},
        Bvh2,
    },
    ploc::PlocBuilder,
    BvhBuildParams,
};
use rayon::prelude::*;

/// A binary tree over `aabbs` with `params`, as obvhs's `build_bvh2` builds it.
pub(crate) fn build_bvh2(aabbs: &[Aabb], params: BvhBuildParams) -> Bvh2 {
    let mut bvh = PlocBuilder::with_capacity(aabbs.len()).build(
        params.ploc_search_distance,
        aabbs,
        (0..aabbs.len() as u32).collect(),
        params.sort_precision,
        params.search_depth_threshold,
    );
    let mut optimizer = Reinserter::default();
    optimizer.run(&mut bvh, params.reinsertion_batch_ratio);
    collapse(
        &mut bvh,
        params.max_prims_per_leaf.clamp(1, 255),
        params.collapse_traversal_cost,
    );
    optimizer.run(
        &mut bvh,
        params.reinsertion_batch_ratio * params.post_collapse_reinsertion_batch_ratio_multiplier,
    );
    bvh
}

/// The working arrays of the reinsertion passes, kept across them.
#[derive(Default)]
struct Reinserter {
    /// Candidate nodes: the largest first, as a set.
    candidates: Vec<(f32, u32)>,
    /// Each node's flag: moved or a neighbour of a move in this batch.
    touched: Vec<bool>,
}

impl Reinserter {
    /// Batches of `ratio` of the nodes, then ever smaller ones (obvhs's sequence 1, 1/3, 1/5,
    /// .., 1/31 of it), so the later batches work at the top of the tree.
    fn run(&mut self, bvh: &mut Bvh2, ratio: f32) {
        if bvh.nodes.is_empty() || bvh.nodes[0].is_leaf() || ratio <= 0.0 {
            return;
        }
        bvh.init_parents_if_uninit();
        bvh.children_are_ordered_after_parents = false;
        self.touched.clear();
        self.touched.resize(bvh.nodes.len(), false);
        for n in (1..32).step_by(2) {
            let batch = ((bvh.nodes.len() as f32 * ratio.min(1.0) / n as f32) as usize).max(1);
            let count = bvh.nodes.len().min(batch + 1);
            // obvhs's counts: the first `2 * count` nodes looked at, `count - 1` moved.
            self.pick_candidates(bvh, count * 2, count - 1);
            self.apply(bvh, count - 1);
        }
    }

    /// As obvhs does: of the first `scan` nodes of the array (near the top of a PLOC tree),
    /// the `keep` of largest surface area, in no particular order (the moves are ordered by
    /// their gain), so a linear selection rather than a sort.
    fn pick_candidates(&mut self, bvh: &Bvh2, scan: usize, keep: usize) {
        self.candidates.clear();
        self.candidates.extend(
            bvh.nodes
                .iter()
                .take(scan)
                .enumerate()
                .skip(1)
                .map(|(i, node)| (node.aabb().half_area(), i as u32)),
        );
        let larger = |a: &(f32, u32), b: &(f32, u32)| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1));
        if keep < self.candidates.len() {
            self.candidates.select_nth_unstable_by(keep, larger);
        }
    }

    /// Finds the best move of the first `count` candidates in parallel, then makes the
    /// gainful ones, largest gain first, skipping any that touches a node already moved.
    fn apply(&mut self, bvh: &mut Bvh2, count: usize) {
        let count = count.min(self.candidates.len());
        let found: &Bvh2 = bvh;
        let mut moves: Vec<Reinsertion> = self.candidates[..count]
            .par_iter()
            .map(|&(_, node)| find_reinsertion(found, node as usize))
            .filter(|r| r.area_diff > 0.0)
            .collect();
        moves.par_sort_unstable_by(|a, b| {
            b.area_diff
                .total_cmp(&a.area_diff)
                .then(a.from.cmp(&b.from))
                .then(a.to.cmp(&b.to))
        });
        self.touched.fill(false);
        for m in &moves {
            let (from, to) = (m.from as usize, m.to as usize);
            // The nodes a move rewrites: obvhs's conflict set.
            let conflicts = [
                to,
                from,
                Bvh2Node::get_sibling_id(from),
                bvh.parents[to] as usize,
                bvh.parents[from] as usize,
            ];
            if conflicts.iter().any(|&c| self.touched[c]) {
                continue;
            }
            for c in conflicts {
                self.touched[c] = true;
            }
            reinsert_node(bvh, from, to);
        }
    }
}
