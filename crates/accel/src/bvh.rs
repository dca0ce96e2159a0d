//! The BVH: built by obvhs (PLOC + reinsertion + leaf collapse into a binary `Bvh2`),
//! converted to our own compact node array, and traversed by our own robust stack loop.
//!
//! Node layout (32 bytes, one half cache line): bounds plus two words. Inner node: `meta == 0`
//! and its children are `nodes[index]` and `nodes[index + 1]`. Leaf: `meta` holds the
//! primitive count in its low 30 bits and the primitive kind (triangle, sphere, cone,
//! instance) in its top two, and `index` the first primitive in that kind's array, which
//! are stored in leaf order (no index indirection). An obvhs leaf holding several kinds
//! becomes a chain of inner nodes, each over one single-kind leaf and the rest of the chain.
//!
//! Children always come after their parent in the array, which makes the depth and the
//! bounds refit simple forward/backward passes.

use glam::{Vec3A, Vec4};
use obvhs::{
    aabb::Aabb,
    bvh2::{node::Bvh2Node, Bvh2},
    BvhBuildParams,
};

use rayon::prelude::*;

use crate::bvh8::{self, Node8};
use crate::collapse::WideNode;
use crate::ray::PreparedRay;

/// Entries of the fixed traversal stack. A tree of depth `D` (root = 1) needs at most
/// `D - 1` entries with near-first ordering; the build guarantees `D <= MAX_DEPTH`.
pub(crate) const STACK_SIZE: usize = 64;
/// Deepest tree the traversal accepts; deeper obvhs trees are replaced by a median split.
pub(crate) const MAX_DEPTH: usize = STACK_SIZE;
/// Largest leaf of the median-split fallback.
const FALLBACK_LEAF_SIZE: usize = 4;
/// Bit position of the primitive kind in a leaf's `meta`.
pub(crate) const KIND_SHIFT: u32 = 30;
const COUNT_MASK: u32 = (1 << KIND_SHIFT) - 1;
/// Kinds of primitives, as stored in a leaf's `meta` (and indices of [`Built::order`]).
pub(crate) const TRIANGLE: u32 = 0;
pub(crate) const SPHERE: u32 = 1;
pub(crate) const CONE: u32 = 2;
/// An instance: a bottom-level [`crate::Accel`] placed by an affine transform.
pub(crate) const INSTANCE: u32 = 3;
/// Number of primitive kinds.
pub(crate) const KINDS: usize = 4;
/// Most primitives of one leaf or of the whole structure (the count field of `meta`).
pub(crate) const MAX_PRIMITIVES: usize = COUNT_MASK as usize;

/// pbrt's `gamma(n) = n eps / (1 - n eps)` with `eps = 2^-24`.
const fn gamma(n: f32) -> f32 {
    let eps = f32::EPSILON * 0.5;
    n * eps / (1.0 - n * eps)
}
/// Exit distances of a slab are widened by this factor (pbrt-v4, `Bounds3::IntersectP`),
/// which bounds the rounding of `(plane - origin) * inv_dir`.
const SLAB_WIDEN: f32 = 1.0 + 2.0 * gamma(3.0);

/// A BVH node, see the module doc.
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Node {
    pub min: [f32; 3],
    pub meta: u32,
    pub max: [f32; 3],
    pub index: u32,
}

impl Node {
    #[inline(always)]
    pub fn is_leaf(&self) -> bool {
        self.meta != 0
    }
    #[inline(always)]
    pub fn prim_count(&self) -> usize {
        (self.meta & COUNT_MASK) as usize
    }
    pub(crate) fn half_area(&self) -> f32 {
        let e = [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ];
        e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
    }

    /// Conservative slab test. Returns the entry distance if the ray's `[tmin, tmax]`
    /// overlaps the box. Zero direction components have `inv_dir = +inf`; `0 * inf = NaN`
    /// arises only when the origin lies on a slab plane, and the NaN-ignoring folds below
    /// then treat that slab as unbounded, so an axis-parallel ray on a box face is kept.
    #[inline(always)]
    fn intersect(&self, ray: &PreparedRay, tmax: f32) -> Option<f32> {
        let t0 = (Vec3A::from(self.min) - ray.origin_a) * ray.inv_dir_a;
        let t1 = (Vec3A::from(self.max) - ray.origin_a) * ray.inv_dir_a;
        let tn = Vec3A::select(ray.dir_neg_a, t1, t0);
        let tf = Vec3A::select(ray.dir_neg_a, t0, t1);
        // `x > acc` / `x < acc` are false for NaN: the accumulator is kept.
        let max_ign = |x: f32, acc: f32| if x > acc { x } else { acc };
        let min_ign = |x: f32, acc: f32| if x < acc { x } else { acc };
        let t_near = max_ign(tn.x, max_ign(tn.y, max_ign(tn.z, ray.tmin)));
        let t_far = min_ign(tf.x, min_ign(tf.y, min_ign(tf.z, f32::INFINITY)));
        let t_far = t_far * SLAB_WIDEN;
        let t_far = if tmax < t_far { tmax } else { t_far };
        (t_near <= t_far).then_some(t_near)
    }
}

/// The converted tree plus the leaf order of the primitives.
///
/// The binary tree (`Node`s) is only an intermediate: it is collapsed into 4-wide nodes
/// ([`Node4`]) for the traversal and then dropped; the root is kept for its bounds and for
/// trees that are a single leaf.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bvh {
    /// The binary root: bounds of everything; a leaf when the whole tree is one leaf.
    pub root: Option<Node>,
    /// The 4-wide nodes (empty when the root is a leaf or the 8-wide layout is used);
    /// `wide[0]` is the root.
    pub wide: Vec<Node4>,
    /// The 8-wide nodes (empty unless that layout was chosen, which needs AVX2).
    pub wide8: Vec<Node8>,
    /// [`bvh8::stack_need`] of `wide8` (0 when it is empty).
    pub stack_need8: usize,
    /// Nodes of the binary tree (inner and leaves) the SAH cost is measured on.
    pub binary_nodes: usize,
    /// Depth of the binary tree (root = 1); the wide tree is never deeper.
    pub depth: usize,
    pub sah_cost: f32,
    /// Whether the median-split fallback replaced a too-deep obvhs tree, or PLOC on a
    /// coincident cluster.
    #[cfg_attr(not(test), allow(dead_code))]
    pub used_fallback: bool,
}

/// Result of [`build`]: the tree and, for each kind (indexed by [`TRIANGLE`], [`SPHERE`],
/// [`CONE`], [`INSTANCE`]), the index within that kind of the primitive in each slot, in
/// leaf order.
pub(crate) struct Built {
    pub bvh: Bvh,
    pub order: [Vec<u32>; KINDS],
}

/// Builds over `aabbs`: the first `counts[TRIANGLE]` entries are triangles, then
/// `counts[SPHERE]` spheres, then `counts[CONE]` cones, then the instances. `stack8`: the 8-wide layout, for a traversal
/// stack of that many entries (a tree that could need more gets the 4-wide layout); `None`
/// for the 4-wide layout.
///
/// Peak memory: obvhs's tree and the primitive boxes are dropped as soon as the binary nodes
/// are made, before the collapse allocates its tables.
pub(crate) fn build(
    aabbs: Vec<Aabb>,
    counts: [usize; KINDS - 1],
    params: BvhBuildParams,
    force_fallback: bool,
    stack8: Option<usize>,
) -> Built {
    if aabbs.is_empty() {
        return Built {
            bvh: Bvh::default(),
            order: Default::default(),
        };
    }
    if !force_fallback && !has_coincident_cluster(&aabbs) {
        let bvh2 = crate::reinsert::build_bvh2(&aabbs, params);
        let binary = convert(bvh2, &aabbs, counts);
        if binary.depth <= MAX_DEPTH {
            drop(aabbs);
            return finish(binary, stack8, false);
        }
    }
    let bvh2 = median_split_bvh2(&aabbs);
    let binary = convert(bvh2, &aabbs, counts);
    drop(aabbs);
    assert!(binary.depth <= MAX_DEPTH, "median split BVH too deep");
    finish(binary, stack8, true)
}

/// The binary tree in our node layout, before the collapse.
struct Binary {
    nodes: Vec<Node>,
    order: [Vec<u32>; KINDS],
    depth: usize,
    parts: Parts,
}

/// Measures the binary tree and collapses it into the chosen wide layout (`stack8` as in
/// [`build`]).
fn finish(binary: Binary, stack8: Option<usize>, used_fallback: bool) -> Built {
    let Binary {
        nodes,
        order,
        depth,
        parts,
    } = binary;
    let sah_cost = sah_cost(&nodes);
    let wide8 = stack8.and_then(|capacity| {
        let wide8 = bvh8::collapse(&nodes, &parts);
        let need = bvh8::stack_need(&wide8);
        (need <= capacity).then_some((wide8, need))
    });
    // Copied onto huge pages: the collapse grows its array as it goes, so it cannot be
    // advised in place; one pass over the finished array is small next to the build.
    let (wide, wide8, stack_need8) = match wide8 {
        Some((wide8, need)) => (Vec::new(), crate::huge::collect(wide8.into_iter()), need),
        None => (
            crate::huge::collect(collapse_wide(&nodes, &parts).into_iter()),
            Vec::new(),
            0,
        ),
    };
    Built {
        bvh: Bvh {
            root: nodes.first().copied(),
            wide,
            wide8,
            stack_need8,
            binary_nodes: nodes.len(),
            depth,
            sah_cost,
            used_fallback,
        },
        order,
    }
}

fn bounds_node(aabb: &Aabb, meta: u32, index: u32) -> Node {
    Node {
        min: aabb.min.to_array(),
        meta,
        max: aabb.max.to_array(),
        index,
    }
}

fn union_of(aabbs: &[Aabb], prims: impl Iterator<Item = u32>) -> Aabb {
    let mut b = Aabb::empty();
    for p in prims {
        b = b.union(&aabbs[p as usize]);
    }
    b
}

/// Depth at which [`convert`] cuts the tree into subtrees converted apart: up to 64 of them,
/// enough to keep every worker busy however unequal they are. Fixed, so the array does not
/// depend on the number of threads.
const CUT_DEPTH: usize = 6;

/// Where the subtrees of [`convert`]'s cut lie in the node array: the inner nodes above the cut
/// (and the subtrees' roots) are `nodes[..top]`, and each subtree's other nodes one range after
/// it, which holds their children too. Lets the collapse's programme run on the subtrees
/// in parallel.
#[derive(Clone, Debug, Default)]
pub(crate) struct Parts {
    pub top: usize,
    pub ranges: Vec<std::ops::Range<usize>>,
}

impl Parts {
    /// The whole array as one sequential part.
    #[cfg(test)]
    pub(crate) fn whole(len: usize) -> Parts {
        Parts {
            top: len,
            ranges: Vec::new(),
        }
    }
}

/// Converts an obvhs `Bvh2` into our node array, splitting mixed leaves and refitting every
/// box from the primitive bounds (so containment never depends on the builder).
///
/// The inner nodes above [`CUT_DEPTH`] come first; each subtree below it is converted on its
/// own (in parallel) and placed after them, its root in the slot its parent points to. The
/// primitives keep the order of a depth-first walk, left child first.
fn convert(bvh2: Bvh2, aabbs: &[Aabb], counts: [usize; KINDS - 1]) -> Binary {
    convert_cut(bvh2, aabbs, counts, CUT_DEPTH)
}

/// [`convert`] with the cut at `cut_depth` (1: the whole tree as one subtree).
fn convert_cut(bvh2: Bvh2, aabbs: &[Aabb], counts: [usize; KINDS - 1], cut_depth: usize) -> Binary {
    let mut starts = [0u32; KINDS];
    for k in 1..KINDS {
        starts[k] = starts[k - 1] + counts[k - 1] as u32;
    }
    let kinds = Kinds {
        starts,
        // Instances are the boxes after the counted kinds.
        triangles_only: counts[0] == aabbs.len(),
    };
    // The cut: inner nodes above it, and the subtrees' roots (left to right) with their slots.
    let mut top_nodes = vec![Node::default()];
    let mut roots = Vec::new();
    let mut work = vec![(0usize, 0usize, 1usize)];
    while let Some((src, dst, depth)) = work.pop() {
        let n: &Bvh2Node = &bvh2.nodes[src];
        if n.is_leaf() || depth >= cut_depth {
            roots.push((src, dst));
            continue;
        }
        let c = top_nodes.len();
        top_nodes.extend([Node::default(); 2]);
        top_nodes[dst] = bounds_node(&Aabb::empty(), 0, c as u32);
        work.push((n.first_index as usize + 1, c + 1, depth + 1));
        work.push((n.first_index as usize, c, depth + 1));
    }
    // Each subtree's size, so that every one is written straight into its place.
    let sizes: Vec<(usize, [usize; KINDS])> = roots
        .par_iter()
        .map(|&(src, _)| kinds.count(&bvh2, src))
        .collect();
    let top = top_nodes.len();
    let (mut end, mut order_at) = (top, [0usize; KINDS]);
    let mut ranges = Vec::with_capacity(roots.len());
    let mut order_starts = Vec::with_capacity(roots.len());
    for (nodes, prims) in &sizes {
        // Its nodes but the root, which goes in the slot above the cut.
        ranges.push(end..end + nodes - 1);
        end += nodes - 1;
        order_starts.push(order_at);
        for (at, p) in order_at.iter_mut().zip(prims) {
            *at += p;
        }
    }
    let mut nodes = vec![Node::default(); end];
    let mut order: [Vec<u32>; KINDS] = std::array::from_fn(|k| vec![0u32; order_at[k]]);
    {
        let (head, mut rest) = nodes.split_at_mut(top);
        head.copy_from_slice(&top_nodes);
        let mut order_rest: [&mut [u32]; KINDS] = order.each_mut().map(|o| o.as_mut_slice());
        let mut jobs = Vec::with_capacity(roots.len());
        for ((range, (_, prims)), (&(src, _), &order_base)) in ranges
            .iter()
            .zip(&sizes)
            .zip(roots.iter().zip(&order_starts))
        {
            let (out, tail) = std::mem::take(&mut rest).split_at_mut(range.len());
            rest = tail;
            let slices: [&mut [u32]; KINDS] = std::array::from_fn(|k| {
                let (mine, tail) = std::mem::take(&mut order_rest[k]).split_at_mut(prims[k]);
                order_rest[k] = tail;
                mine
            });
            jobs.push((src, range.start, out, slices, order_base));
        }
        let subtree_roots: Vec<Node> = jobs
            .into_par_iter()
            .map(|(src, base, out, slices, order_base)| {
                let mut sink = Sink {
                    base,
                    root: Node::default(),
                    out,
                    next: 1,
                    order: slices,
                    filled: [0; KINDS],
                    order_base,
                };
                kinds.convert_into(&bvh2, aabbs, src, &mut sink);
                sink.refit();
                sink.root
            })
            .collect();
        for (root, &(_, dst)) in subtree_roots.into_iter().zip(&roots) {
            head[dst] = root;
        }
    }
    drop(bvh2);
    // Refit the inner nodes above the cut; the subtrees refitted their own.
    for i in (0..top).rev() {
        if !nodes[i].is_leaf() {
            let c = nodes[i].index as usize;
            nodes[i] = union_node(&nodes[c], &nodes[c + 1], c as u32);
        }
    }
    let depth = tree_depth(&nodes);
    Binary {
        nodes,
        order,
        depth,
        parts: Parts { top, ranges },
    }
}

/// The inner node over `l` and `r`, whose children are at `index` and `index + 1`.
fn union_node(l: &Node, r: &Node, index: u32) -> Node {
    Node {
        min: [0, 1, 2].map(|k| l.min[k].min(r.min[k])),
        meta: 0,
        max: [0, 1, 2].map(|k| l.max[k].max(r.max[k])),
        index,
    }
}

/// Which kind each primitive index of the builder's boxes is (they come kind after kind).
struct Kinds {
    starts: [u32; KINDS],
    /// Every primitive is a triangle: no leaf needs looking into.
    triangles_only: bool,
}

impl Kinds {
    fn of(&self, p: u32) -> u32 {
        (1..KINDS as u32)
            .rev()
            .find(|&k| p >= self.starts[k as usize])
            .unwrap_or(TRIANGLE)
    }

    /// The kinds present in an obvhs leaf's primitives, as a bit set.
    fn present(&self, prims: &[u32]) -> u32 {
        if self.triangles_only {
            return u32::from(!prims.is_empty()) << TRIANGLE;
        }
        prims.iter().fold(0, |set, &p| set | 1 << self.of(p))
    }

    /// The nodes [`Kinds::convert_into`] makes for the subtree at `src`, and its primitives
    /// of each kind.
    fn count(&self, bvh2: &Bvh2, src: usize) -> (usize, [usize; KINDS]) {
        let (mut nodes, mut prims) = (1usize, [0usize; KINDS]);
        let mut work = vec![src];
        while let Some(src) = work.pop() {
            let n = &bvh2.nodes[src];
            if n.is_leaf() {
                if self.triangles_only {
                    prims[TRIANGLE as usize] += n.prim_count as usize;
                    continue;
                }
                let range = n.first_index as usize..(n.first_index + n.prim_count) as usize;
                let leaf = &bvh2.primitive_indices[range];
                for &p in leaf {
                    prims[self.of(p) as usize] += 1;
                }
                // A leaf of k kinds is a chain of k - 1 inner nodes over k leaves.
                nodes += 2 * (self.present(leaf).count_ones().max(1) as usize - 1);
            } else {
                nodes += 2;
                work.push(n.first_index as usize + 1);
                work.push(n.first_index as usize);
            }
        }
        (nodes, prims)
    }

    /// Converts the subtree of `bvh2` at node `src` into `sink` (see [`convert`]).
    fn convert_into(&self, bvh2: &Bvh2, aabbs: &[Aabb], src: usize, sink: &mut Sink<'_>) {
        let mut work = vec![(src, 0usize)];
        while let Some((src, dst)) = work.pop() {
            let n: &Bvh2Node = &bvh2.nodes[src];
            if n.is_leaf() {
                let range = n.first_index as usize..(n.first_index + n.prim_count) as usize;
                let prims = &bvh2.primitive_indices[range];
                let present = self.present(prims);
                // Most leaves (every one of a mesh-only scene) hold one kind: no grouping.
                if present.count_ones() <= 1 {
                    let k = present.trailing_zeros().min(KINDS as u32 - 1);
                    let node = sink.leaf(aabbs, prims.iter().copied(), k, &self.starts);
                    *sink.node(dst) = node;
                    continue;
                }
                // Single-kind leaves for each kind present, joined by inner nodes.
                let mut slot = dst;
                let mut left = present;
                while left != 0 {
                    let k = left.trailing_zeros();
                    left &= left - 1;
                    let of_kind = prims.iter().copied().filter(|&p| self.of(p) == k);
                    let node = sink.leaf(aabbs, of_kind, k, &self.starts);
                    if left == 0 {
                        *sink.node(slot) = node;
                    } else {
                        let c = sink.pair();
                        *sink.node(c) = node;
                        *sink.node(slot) = bounds_node(&Aabb::empty(), 0, sink.global(c));
                        slot = c + 1;
                    }
                }
            } else {
                let c = sink.pair();
                *sink.node(dst) = bounds_node(&Aabb::empty(), 0, sink.global(c));
                // Pop the left child first, so siblings' subtrees stay roughly contiguous.
                work.push((n.first_index as usize + 1, c + 1));
                work.push((n.first_index as usize, c));
            }
        }
    }
}

/// Where one subtree of [`convert`] is written: its root apart (it goes in the slot above the
/// cut), its other nodes in `out` (local node `j >= 1` is `out[j - 1]`, global `base + j - 1`),
/// its primitives in its own slice of each kind's order (global position `order_base + i`).
struct Sink<'a> {
    base: usize,
    root: Node,
    out: &'a mut [Node],
    /// The next free local node.
    next: usize,
    order: [&'a mut [u32]; KINDS],
    filled: [usize; KINDS],
    order_base: [usize; KINDS],
}

impl Sink<'_> {
    fn node(&mut self, local: usize) -> &mut Node {
        match local {
            0 => &mut self.root,
            j => &mut self.out[j - 1],
        }
    }

    fn global(&self, local: usize) -> u32 {
        (self.base + local - 1) as u32
    }

    /// Two new sibling nodes; the first's local index.
    fn pair(&mut self) -> usize {
        let c = self.next;
        self.next += 2;
        c
    }

    /// A leaf of `prims`, all of kind `kind`.
    fn leaf(
        &mut self,
        aabbs: &[Aabb],
        prims: impl Iterator<Item = u32> + Clone,
        kind: u32,
        starts: &[u32; KINDS],
    ) -> Node {
        let k = kind as usize;
        let first = self.order_base[k] + self.filled[k];
        let mut count = 0u32;
        for p in prims.clone() {
            self.order[k][self.filled[k]] = p - starts[k];
            self.filled[k] += 1;
            count += 1;
        }
        let meta = count | (kind << KIND_SHIFT);
        bounds_node(&union_of(aabbs, prims), meta, first as u32)
    }

    /// Refits the subtree's inner nodes bottom-up (children come after their parents).
    fn refit(&mut self) {
        let base = self.base;
        for j in (0..self.out.len()).rev() {
            let n = self.out[j];
            if !n.is_leaf() {
                let c = n.index as usize - base;
                self.out[j] = union_node(&self.out[c], &self.out[c + 1], n.index);
            }
        }
        if !self.root.is_leaf() {
            let c = self.root.index as usize - base;
            self.root = union_node(&self.out[c], &self.out[c + 1], self.root.index);
        }
    }
}

/// Maximum depth (root = 1).
fn tree_depth(nodes: &[Node]) -> usize {
    let mut depth = vec![0u32; nodes.len()];
    depth[0] = 1;
    let mut max = 1;
    for i in 0..nodes.len() {
        max = max.max(depth[i]);
        if !nodes[i].is_leaf() {
            let c = nodes[i].index as usize;
            depth[c] = depth[i] + 1;
            depth[c + 1] = depth[i] + 1;
        }
    }
    max as usize
}

/// SAH cost with traversal and intersection costs 1:
/// `sum_inner A(n)/A(root) + sum_leaf A(n)/A(root) * prims(n)` (half areas).
fn sah_cost(nodes: &[Node]) -> f32 {
    let root = nodes[0].half_area();
    let inv = if root > 0.0 { 1.0 / root } else { 0.0 };
    let mut cost = 0.0f64;
    for n in nodes {
        let w = if n.is_leaf() {
            n.prim_count() as f64
        } else {
            1.0
        };
        let a = if root > 0.0 {
            (n.half_area() * inv) as f64
        } else {
            1.0
        };
        cost += w * a;
    }
    cost as f32
}

/// Primitives sharing one box beyond this many make PLOC quadratic: every candidate
/// neighbour ties, few pairs are mutual, and each pass merges only a handful (20,000 copies
/// of one triangle took 15 s). Far above any cluster real geometry has.
const MAX_COINCIDENT: u32 = 4096;

/// The most buckets of [`has_coincident_cluster`]'s counting table (4 MiB of counters): a
/// bucket then holds about n / 2^20 distinct boxes by chance (16 at 16M primitives), far
/// below [`MAX_COINCIDENT`].
const CLUSTER_BUCKETS: usize = 1 << 20;

/// True when more than [`MAX_COINCIDENT`] primitives may share one box (they hash to one
/// bucket; a false alarm costs only the median-split build, never a wrong tree). One pass,
/// no allocation that grows with the scene.
fn has_coincident_cluster(aabbs: &[Aabb]) -> bool {
    if aabbs.len() <= MAX_COINCIDENT as usize {
        return false;
    }
    // As many buckets as boxes (up to the cap): about one box per bucket by chance.
    let buckets = aabbs.len().next_power_of_two().min(CLUSTER_BUCKETS);
    let shift = 64 - buckets.trailing_zeros();
    let mut counts = vec![0u32; buckets];
    for b in aabbs {
        // FNV-1a over the six coordinates' bits; its top bits pick the bucket.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for v in b.min.to_array().into_iter().chain(b.max.to_array()) {
            h = (h ^ u64::from(v.to_bits())).wrapping_mul(0x0100_0000_01b3);
        }
        let slot = &mut counts[(h >> shift) as usize];
        *slot += 1;
        if *slot > MAX_COINCIDENT {
            return true;
        }
    }
    false
}

/// Object-median split on the largest centroid axis: depth <= ceil(log2(n)) + 1, whatever
/// the input. Used when obvhs produced a tree deeper than [`MAX_DEPTH`], or would take
/// quadratic time on coincident primitives ([`has_coincident_cluster`]).
fn median_split_bvh2(aabbs: &[Aabb]) -> Bvh2 {
    let mut indices: Vec<u32> = (0..aabbs.len() as u32).collect();
    let mut nodes = vec![Bvh2Node::default()];
    let mut work = vec![(0usize, 0usize, aabbs.len())];
    let centroid = |i: u32| aabbs[i as usize].center();
    while let Some((slot, start, end)) = work.pop() {
        let aabb = union_of(aabbs, indices[start..end].iter().copied());
        if end - start <= FALLBACK_LEAF_SIZE {
            nodes[slot] = Bvh2Node::new(aabb, (end - start) as u32, start as u32);
            continue;
        }
        let mut cb = Aabb::empty();
        for &i in &indices[start..end] {
            cb.extend(centroid(i));
        }
        let axis = cb.largest_axis();
        let mid = (start + end) / 2;
        indices[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            centroid(a)[axis].total_cmp(&centroid(b)[axis])
        });
        let c = nodes.len();
        nodes.push(Bvh2Node::default());
        nodes.push(Bvh2Node::default());
        nodes[slot] = Bvh2Node::new(aabb, 0, c as u32);
        work.push((c, start, mid));
        work.push((c + 1, mid, end));
    }
    Bvh2 {
        nodes,
        primitive_indices: indices,
        ..Default::default()
    }
}

/// A 4-wide node (two cache lines), children in the order the collapse found them.
pub(crate) type Node4 = WideNode<4>;

/// Collapses the binary tree into 4-wide nodes chosen by the SAH programme of
/// [`crate::collapse`].
fn collapse_wide(nodes: &[Node], parts: &Parts) -> Vec<Node4> {
    crate::collapse::collapse::<4>(nodes, parts, |_, _| [0, 1, 2, 3])
}

impl Bvh {
    /// Renumbers triangle leaves for packets of four ([`crate::triangle::Triangle4`]): each
    /// triangle leaf's `index` becomes its first packet, and the leaf's triangles fill
    /// `ceil(count / 4)` packets of their own. Returns, per packet lane, the position in the
    /// triangle leaf order it holds (`None` for padding).
    pub fn pack_triangle_leaves(&mut self) -> Vec<Option<u32>> {
        let mut lanes = Vec::new();
        let mut pack = |index: &mut u32, meta: u32| {
            if meta == 0 || meta >> KIND_SHIFT != TRIANGLE {
                return;
            }
            let count = (meta & COUNT_MASK) as usize;
            let first = *index as usize;
            *index = (lanes.len() / 4) as u32;
            let packets = count.div_ceil(4);
            for i in 0..packets * 4 {
                lanes.push((i < count).then_some((first + i) as u32));
            }
        };
        if let Some(root) = &mut self.root {
            if root.is_leaf() {
                pack(&mut root.index, root.meta);
            }
        }
        for node in &mut self.wide {
            for slot in 0..4 {
                pack(&mut node.index[slot], node.meta[slot]);
            }
        }
        for node in &mut self.wide8 {
            for slot in 0..8 {
                pack(&mut node.index[slot], node.meta[slot]);
            }
        }
        lanes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(p: Vec3A, size: f32) -> Aabb {
        Aabb {
            min: p,
            max: p + Vec3A::splat(size),
        }
    }

    #[test]
    fn coincident_clusters_are_found_and_ordinary_scenes_are_not() {
        // 5,000 copies of one box among 100,000 distinct ones: a cluster.
        let mut rng = crate::test_rng::Rng::new(7);
        let mut aabbs: Vec<Aabb> = (0..100_000)
            .map(|_| boxed(Vec3A::from(rng.vec3(-10.0, 10.0)), 0.01))
            .collect();
        assert!(!has_coincident_cluster(&aabbs));
        aabbs.extend(std::iter::repeat_n(boxed(Vec3A::ONE, 0.5), 5_000));
        assert!(has_coincident_cluster(&aabbs));
        // A million distinct boxes on a regular grid (many share coordinates, none a box).
        let grid: Vec<Aabb> = (0..1_000_000)
            .map(|i| {
                boxed(
                    Vec3A::new(
                        (i % 100) as f32,
                        (i / 100 % 100) as f32,
                        (i / 10_000) as f32,
                    ),
                    0.5,
                )
            })
            .collect();
        assert!(!has_coincident_cluster(&grid));
    }

    #[test]
    fn a_coincident_cluster_builds_a_balanced_tree() {
        let aabbs = vec![boxed(Vec3A::ZERO, 1.0); 50_000];
        let built = build(
            aabbs,
            [50_000, 0, 0],
            BvhBuildParams::medium_build(),
            false,
            None,
        );
        assert!(built.bvh.used_fallback);
        // The median split's bound, ceil(log2(n / leaf)) + 1.
        assert!(built.bvh.depth <= 15, "depth {}", built.bvh.depth);
        assert_eq!(built.order[TRIANGLE as usize].len(), 50_000);
    }

    /// obvhs's parallel PLOC sorts by Morton code alone (an unstable parallel sort), runs
    /// its searches in chunks per worker, and switches to parallel passes at fixed sizes
    /// (up to 500,000 nodes): boxes in groups of four sharing one centre (equal codes, so
    /// the sort's tie order decides the leaves' order), enough of them to take every
    /// parallel branch, must still build one tree on any number of threads.
    #[test]
    fn morton_ties_build_the_same_tree_on_any_number_of_threads() {
        let mut rng = crate::test_rng::Rng::new(5);
        let aabbs: Vec<Aabb> = (0..130_000)
            .flat_map(|_| {
                let centre = Vec3A::from(rng.vec3(-50.0, 50.0));
                let sizes = [0.1, 0.2, 0.3, 0.4].map(|k| k * rng.range(0.5, 1.0));
                sizes.map(|h| Aabb::new(centre - Vec3A::splat(h), centre + Vec3A::splat(h)))
            })
            .collect();
        assert!(!has_coincident_cluster(&aabbs));
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let counts = [aabbs.len(), 0, 0];
            let params = crate::BuildPreset::default().params();
            let stack8 = Some(crate::bvh8::STACK8_SIZE);
            let built = pool.install(|| build(aabbs.clone(), counts, params, false, stack8));
            (wide_and_order(&built), built.bvh.sah_cost.to_bits())
        };
        let one = on(1);
        assert!(one == on(2) && one == on(3));
    }

    /// Triangles' boxes then spheres' scattered through them, so some leaves mix kinds.
    fn mixed_boxes(n: usize) -> (Vec<Aabb>, [usize; KINDS - 1]) {
        let mut rng = crate::test_rng::Rng::new(11);
        let aabbs = (0..n)
            .map(|_| boxed(Vec3A::from(rng.vec3(-10.0, 10.0)), rng.range(0.05, 1.0)))
            .collect();
        (aabbs, [n * 3 / 4, n - n * 3 / 4, 0])
    }

    fn wide_and_order(built: &Built) -> (Vec<Node8>, Vec<Node4>, [Vec<u32>; KINDS]) {
        (
            built.bvh.wide8.clone(),
            built.bvh.wide.clone(),
            built.order.clone(),
        )
    }

    #[test]
    fn the_tree_is_the_same_on_any_number_of_threads() {
        let (aabbs, mixed) = mixed_boxes(30_000);
        let params = crate::BuildPreset::default().params();
        for (counts, stack8) in [
            (mixed, Some(crate::bvh8::STACK8_SIZE)),
            (mixed, None),
            ([aabbs.len(), 0, 0], Some(crate::bvh8::STACK8_SIZE)),
            // The boxes after the counted kinds are instances.
            ([aabbs.len() / 2, 0, 0], Some(crate::bvh8::STACK8_SIZE)),
        ] {
            let on = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let built = pool.install(|| build(aabbs.clone(), counts, params, false, stack8));
                (wide_and_order(&built), built.bvh.sah_cost.to_bits())
            };
            let one = on(1);
            assert!(!one.0 .0.is_empty() || !one.0 .1.is_empty());
            assert!(one == on(2) && one == on(3));
        }
    }

    #[test]
    fn the_cut_conversion_makes_the_whole_trees_collapse() {
        let (aabbs, mixed) = mixed_boxes(20_000);
        let params = crate::BuildPreset::default().params();
        let bvh2 = crate::reinsert::build_bvh2(&aabbs, params);
        let with_instances = [aabbs.len() / 2, 0, 0];
        for counts in [mixed, with_instances, [aabbs.len(), 0, 0]] {
            let whole = finish(
                convert_cut(bvh2.clone(), &aabbs, counts, 1),
                Some(64),
                false,
            );
            for cut in [2, 4, CUT_DEPTH, 40] {
                let binary = convert_cut(bvh2.clone(), &aabbs, counts, cut);
                assert!(binary.parts.ranges.len() > 1);
                let cut_built = finish(binary, Some(64), false);
                let same = wide_and_order(&cut_built) == wide_and_order(&whole);
                assert!(same, "cut at {cut}");
                // Every primitive once, in its own kind's order (instances: the rest).
                let rest = aabbs.len() - counts.iter().sum::<usize>();
                let kinds = [counts[0], counts[1], counts[2], rest];
                for (k, order) in cut_built.order.iter().enumerate() {
                    let mut seen = order.clone();
                    seen.sort_unstable();
                    assert!(seen.iter().copied().eq(0..kinds[k] as u32), "kind {k}");
                }
                assert_eq!(cut_built.bvh.depth, whole.bvh.depth);
            }
        }
    }

    #[test]
    fn nan_lanes_keep_the_accumulator() {
        let acc = Vec4::new(1.0, -2.0, 0.5, f32::INFINITY);
        let x = Vec4::new(f32::NAN, 3.0, f32::NAN, -1.0);
        assert_eq!(max_ign(x, acc).to_array(), [1.0, 3.0, 0.5, f32::INFINITY]);
        assert_eq!(min_ign(x, acc).to_array(), [1.0, -2.0, 0.5, -1.0]);
    }
}

/// A leaf as the traversal hands it to the primitive tests.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LeafRef {
    pub index: u32,
    pub meta: u32,
}

impl LeafRef {
    /// The primitive kind: [`TRIANGLE`], [`SPHERE`], [`CONE`] or [`INSTANCE`].
    #[inline(always)]
    pub fn kind(&self) -> u32 {
        self.meta >> KIND_SHIFT
    }
    #[inline(always)]
    pub fn prim_count(&self) -> usize {
        (self.meta & COUNT_MASK) as usize
    }
}

/// Pops the traversal stack down to the next subtree whose entry distance is within `tmax`
/// (farther ones cannot hold a nearer hit) and returns its `(index, meta)`; `None` when the
/// stack runs empty. Entries `..sp` must have been written. `CHECK` false pops the top
/// entry unchecked: for a traversal whose `tmax` never shrinks below the distances it
/// pushed (occlusion, which stops at its first hit).
#[inline(always)]
pub(crate) fn pop_in_reach<const CHECK: bool>(
    stack: &[std::mem::MaybeUninit<(u32, u32, f32)>],
    sp: &mut usize,
    tmax: f32,
) -> Option<(u32, u32)> {
    while *sp > 0 {
        *sp -= 1;
        // SAFETY: `stack[*sp]` was written by the push that raised `sp` above it.
        let (index, meta, t) = unsafe { stack[*sp].assume_init() };
        if !CHECK || t <= tmax {
            return Some((index, meta));
        }
    }
    None
}

/// Entries of the 4-wide traversal stack: at most three siblings are pushed per level of a
/// tree no deeper than [`MAX_DEPTH`].
const STACK4_SIZE: usize = 3 * MAX_DEPTH;

/// `if x > acc { x } else { acc }` per lane, for an accumulator that is never NaN: a NaN `x`
/// keeps the accumulator. glam's `max` is SSE's `maxps(x, acc)`, which is exactly
/// `x > acc ? x : acc` (the second operand on NaN), one instruction instead of a compare and
/// a blend; on the scalar backends it is `f32::max`, which also returns the non-NaN operand.
#[inline(always)]
fn max_ign(x: Vec4, acc: Vec4) -> Vec4 {
    x.max(acc)
}

/// `if x < acc { x } else { acc }` per lane, for an accumulator that is never NaN (`minps`).
#[inline(always)]
fn min_ign(x: Vec4, acc: Vec4) -> Vec4 {
    x.min(acc)
}

impl Bvh {
    /// Near-child-first stack traversal over the wide nodes. `leaf(leaf, &mut tmax)` tests
    /// the primitives of a leaf, may lower `tmax`, and returns `true` to stop (any-hit
    /// queries). `SORT`: order hit children by entry distance (closest-hit queries); the
    /// 8-wide layout otherwise visits them in octant order ([`crate::bvh8`]).
    ///
    /// The node test is [`Node::intersect`]'s conservative slab test on four boxes at once,
    /// with the same operations in the same order per lane (so the same rounding and the same
    /// NaN handling). The planes a ray enters and leaves through are picked once per ray from
    /// the signs of its direction.
    #[inline(always)]
    pub fn traverse<const SORT: bool, F: FnMut(LeafRef, &mut f32) -> bool>(
        &self,
        ray: &PreparedRay,
        mut leaf: F,
    ) {
        let Some(root) = &self.root else {
            return;
        };
        let mut tmax = ray.tmax;
        if root.intersect(ray, tmax).is_none() {
            return;
        }
        if root.is_leaf() {
            leaf(
                LeafRef {
                    index: root.index,
                    meta: root.meta,
                },
                &mut tmax,
            );
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if !self.wide8.is_empty() {
            // SAFETY: the 8-wide layout is only built when the CPU has AVX2
            // (`Layout::resolve`).
            unsafe { bvh8::traverse::<SORT, F>(&self.wide8, ray, tmax, leaf) };
            return;
        }
        let wide = &self.wide[..];
        let neg = [
            ray.dir_neg_a.test(0) as usize,
            ray.dir_neg_a.test(1) as usize,
            ray.dir_neg_a.test(2) as usize,
        ];
        let near = [3 * neg[0], 1 + 3 * neg[1], 2 + 3 * neg[2]];
        let far = [3 - 3 * neg[0], 4 - 3 * neg[1], 5 - 3 * neg[2]];
        let o = ray.origin_a;
        let inv = ray.inv_dir_a;
        let (ox, oy, oz) = (Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z));
        let (ix, iy, iz) = (Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z));
        let tmin4 = Vec4::splat(ray.tmin);
        let inf4 = Vec4::splat(f32::INFINITY);
        let widen4 = Vec4::splat(SLAB_WIDEN);

        // Uninitialised: zeroing 2 KiB per ray would cost more than a shallow traversal.
        // Entries `..sp` are always written before they are read.
        let mut stack = [std::mem::MaybeUninit::<(u32, u32, f32)>::uninit(); STACK4_SIZE];
        let mut sp = 0usize;
        let (mut index, mut meta) = (0u32, 0u32);
        loop {
            if meta != 0 {
                if leaf(LeafRef { index, meta }, &mut tmax) {
                    return;
                }
            } else {
                let n = &wide[index as usize];
                let p = &n.planes;
                let tnx = (Vec4::from(p[near[0]]) - ox) * ix;
                let tny = (Vec4::from(p[near[1]]) - oy) * iy;
                let tnz = (Vec4::from(p[near[2]]) - oz) * iz;
                let tfx = (Vec4::from(p[far[0]]) - ox) * ix;
                let tfy = (Vec4::from(p[far[1]]) - oy) * iy;
                let tfz = (Vec4::from(p[far[2]]) - oz) * iz;
                let t_near = max_ign(tnx, max_ign(tny, max_ign(tnz, tmin4)));
                let t_far = min_ign(tfx, min_ign(tfy, min_ign(tfz, inf4))) * widen4;
                let tmax4 = Vec4::splat(tmax);
                let t_far = min_ign(tmax4, t_far);
                let mut mask = t_near.cmple(t_far).bitmask();
                if mask != 0 {
                    let first = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        index = n.index[first];
                        meta = n.meta[first];
                        continue;
                    }
                    // Two to four children: push all but the nearest, farthest first.
                    let tn = t_near.to_array();
                    let mut ids = [first, 0, 0, 0];
                    let mut k = 1;
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        // Insertion into `ids[..k]`, sorted by decreasing distance.
                        let mut j = k;
                        while j > 0 && tn[ids[j - 1]] < tn[i] {
                            ids[j] = ids[j - 1];
                            j -= 1;
                        }
                        ids[j] = i;
                        k += 1;
                    }
                    for &i in &ids[..k - 1] {
                        stack[sp].write((n.index[i], n.meta[i], tn[i]));
                        sp += 1;
                    }
                    let i = ids[k - 1];
                    index = n.index[i];
                    meta = n.meta[i];
                    continue;
                }
            }
            let Some((i, m)) = pop_in_reach::<SORT>(&stack, &mut sp, tmax) else {
                return;
            };
            (index, meta) = (i, m);
        }
    }
}
