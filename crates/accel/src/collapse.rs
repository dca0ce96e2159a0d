//! SAH-optimal collapse of the binary tree into nodes of up to `N` children.
//!
//! The dynamic programme of Ylitie, Karras and Laine, "Efficient Incoherent Ray Traversal on
//! GPUs Through Compressed Wide BVHs" (HPG 2017, section 4.1), over our binary nodes: for
//! every binary node `n` and every `j` in `1..=N`, the least SAH cost of covering `n`'s
//! subtree with at most `j` children of a wide node. A single child is either a leaf (the
//! whole subtree, when it holds one kind of primitive and no more than the leaf limit) or a
//! wide node whose children are split between `n`'s two binary children. Leaves are also
//! formed here: obvhs builds down to single primitives and the programme decides where to
//! stop, with the cost of a triangle leaf counted in packets of four (`ceil(count / 4)`
//! packet tests), which is what the traversal pays.
//!
//! Leaves merged from a subtree name a contiguous range of their kind's leaf order: the
//! conversion emits leaves depth first, left before right, so each subtree's primitives of
//! one kind are consecutive.

use rayon::prelude::*;

use crate::bvh::{Node, Parts, INSTANCE, KIND_SHIFT, TRIANGLE};

/// Cost of one wide-node test, the unit of the costs below.
const COST_NODE: f32 = 1.0;
/// Cost of one 4-triangle packet test, relative to a node test. Measured, not counted: a
/// node test also pays for ordering and pushing its hit children, and a node is four cache
/// lines against a packet's three, while a leaf's further packets are consecutive in memory
/// (prefetched as a stream). Cheaper packets made the large mesh's rays faster against
/// Embree without the small scenes losing (the sweep is in `docs/performance.md`).
const COST_PACKET: f32 = 0.25;
/// Cost of one sphere or cone test.
const COST_OTHER: f32 = 1.0;
/// Cost of entering one instance: transforming the ray and traversing the bottom level's
/// root and first levels, so the top level keeps instances in leaves of their own unless
/// their boxes coincide.
const COST_INSTANCE: f32 = 8.0;
/// Most primitives in a leaf the programme forms (obvhs's own leaves are at most 8, and it
/// builds down to single primitives, so every size up to this is available). With cheap
/// packets the programme wants larger leaves than 8; 24 was the best limit on the large
/// mesh and near the best on the sliver-heavy gears (the sweep is in `docs/performance.md`).
const MAX_LEAF: u32 = 24;

/// A wide node of up to `N` children in SoA order: `planes[0..3]` are the min x, y, z of the
/// children, `planes[3..6]` the max, and per child the `index` / `meta` pair of [`Node`]
/// (`meta == 0`: inner, `index` is another wide node; otherwise a leaf). Unused slots have an
/// empty box (`min = +inf`, `max = -inf`), which every ray misses. Cache-line aligned: 128
/// bytes for 4 children, 256 for 8.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WideNode<const N: usize> {
    pub planes: [[f32; N]; 6],
    pub index: [u32; N],
    pub meta: [u32; N],
}

impl<const N: usize> WideNode<N> {
    /// A node with every slot empty.
    pub const EMPTY: WideNode<N> = WideNode {
        planes: [
            [f32::INFINITY; N],
            [f32::INFINITY; N],
            [f32::INFINITY; N],
            [f32::NEG_INFINITY; N],
            [f32::NEG_INFINITY; N],
            [f32::NEG_INFINITY; N],
        ],
        index: [0; N],
        meta: [0; N],
    };
}

/// Collapses the binary tree into wide nodes chosen by the programme; `slots(nodes, kids)`
/// says which slot each child takes (the 8-wide layout orders them by octant). Every wide
/// child is at least one binary level below its parent, so the wide tree is no deeper than
/// the binary one. Empty when the binary root is a leaf.
pub(crate) fn collapse<const N: usize>(
    nodes: &[Node],
    parts: &Parts,
    slots: impl Fn(&[Node], &[Child]) -> [usize; N],
) -> Vec<WideNode<N>> {
    if nodes.first().is_none_or(|n| n.is_leaf()) {
        return Vec::new();
    }
    let plan = Plan::<N>::new(nodes, parts);
    let mut wide = vec![WideNode::EMPTY];
    let mut work = vec![(0usize, 0usize)];
    while let Some((b, w)) = work.pop() {
        let (kids, k) = plan.children(nodes, b);
        let slot_of = slots(nodes, &kids[..k]);
        let mut node = WideNode::EMPTY;
        for (kid, &slot) in kids[..k].iter().zip(&slot_of[..k]) {
            let n = &nodes[kid.node];
            for axis in 0..3 {
                node.planes[axis][slot] = n.min[axis];
                node.planes[3 + axis][slot] = n.max[axis];
            }
            if let Some((index, meta)) = kid.leaf {
                node.index[slot] = index;
                node.meta[slot] = meta;
            } else {
                node.index[slot] = wide.len() as u32;
                wide.push(WideNode::EMPTY);
                work.push((kid.node, node.index[slot] as usize));
            }
        }
        wide[w] = node;
    }
    wide
}

/// A child slot of a wide node: binary node `node`, either as a leaf (`index`, `meta` as in
/// [`Node`]) or as the root of another wide node (`leaf` is `None`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Child {
    pub node: usize,
    pub leaf: Option<(u32, u32)>,
}

/// The programme's choices for every binary node.
pub(crate) struct Plan<const N: usize> {
    /// `cost[n][j - 1]`: least cost of covering `n` with at most `j` slots.
    cost: Vec<[f32; N]>,
    /// `split[n][j - 1]`: slots given to the left child for `cost[n][j - 1]`; 0 when `n`
    /// itself is the one slot.
    split: Vec<[u8; N]>,
    /// Slots given to the left child when `n` is a wide node.
    inner_split: Vec<u8>,
    /// `(index, meta)` when `n` is best as a leaf (its single-slot choice).
    leaf: Vec<Option<(u32, u32)>>,
}

impl<const N: usize> Plan<N> {
    /// Runs the programme bottom-up (children come after their parents in `nodes`): the
    /// subtrees of `parts` in parallel, then the nodes above them.
    pub fn new(nodes: &[Node], parts: &Parts) -> Plan<N> {
        let len = nodes.len();
        let mut plan = Plan {
            cost: vec![[f32::INFINITY; N]; len],
            split: vec![[0; N]; len],
            inner_split: vec![1; len],
            leaf: vec![None; len],
        };
        let mut single: Vec<Option<(u32, u32, u32)>> = vec![None; len];
        let (_, mut rest) = plan.rows(&mut single).split_at(parts.top);
        let mut pieces = Vec::with_capacity(parts.ranges.len());
        for range in &parts.ranges {
            let (piece, tail) = rest.split_at(range.len());
            pieces.push((piece, range.clone()));
            rest = tail;
        }
        pieces.into_par_iter().for_each(|(mut rows, range)| {
            for n in range.rev() {
                rows.plan(nodes, n);
            }
        });
        let mut rows = plan.rows(&mut single);
        for n in (0..parts.top.min(len)).rev() {
            rows.plan(nodes, n);
        }
        plan
    }

    fn rows<'a>(&'a mut self, single: &'a mut [Option<(u32, u32, u32)>]) -> Rows<'a, N> {
        Rows {
            base: 0,
            cost: &mut self.cost,
            split: &mut self.split,
            inner_split: &mut self.inner_split,
            leaf: &mut self.leaf,
            single,
        }
    }

    /// The children of the wide node made from inner binary node `b`, at most `N`.
    pub fn children(&self, nodes: &[Node], b: usize) -> ([Child; N], usize) {
        let mut out = [Child {
            node: 0,
            leaf: None,
        }; N];
        let mut k = 0;
        let l = nodes[b].index as usize;
        let left = self.inner_split[b] as usize;
        self.gather(nodes, l, left, &mut out, &mut k);
        self.gather(nodes, l + 1, N - left, &mut out, &mut k);
        (out, k)
    }

    fn gather(&self, nodes: &[Node], n: usize, slots: usize, out: &mut [Child; N], k: &mut usize) {
        let split = self.split[n][slots - 1] as usize;
        if split == 0 {
            out[*k] = Child {
                node: n,
                leaf: self.leaf[n],
            };
            *k += 1;
        } else {
            let l = nodes[n].index as usize;
            self.gather(nodes, l, split, out, k);
            self.gather(nodes, l + 1, slots - split, out, k);
        }
    }
}

/// The programme's rows for the nodes `base..base + len`, to fill one part of the tree while
/// another worker fills the next. `single`: per node, the kind, first position and count of
/// its primitives if they are all of one kind (`None` for a mixed subtree).
struct Rows<'a, const N: usize> {
    base: usize,
    cost: &'a mut [[f32; N]],
    split: &'a mut [[u8; N]],
    inner_split: &'a mut [u8],
    leaf: &'a mut [Option<(u32, u32)>],
    single: &'a mut [Option<(u32, u32, u32)>],
}

impl<'a, const N: usize> Rows<'a, N> {
    /// The first `mid` rows and the rest.
    fn split_at(self, mid: usize) -> (Rows<'a, N>, Rows<'a, N>) {
        let (c0, c1) = self.cost.split_at_mut(mid);
        let (s0, s1) = self.split.split_at_mut(mid);
        let (i0, i1) = self.inner_split.split_at_mut(mid);
        let (l0, l1) = self.leaf.split_at_mut(mid);
        let (g0, g1) = self.single.split_at_mut(mid);
        let head = Rows {
            base: self.base,
            cost: c0,
            split: s0,
            inner_split: i0,
            leaf: l0,
            single: g0,
        };
        let tail = Rows {
            base: self.base + mid,
            cost: c1,
            split: s1,
            inner_split: i1,
            leaf: l1,
            single: g1,
        };
        (head, tail)
    }

    /// Fills node `n`'s row from its children's (which these rows hold too).
    fn plan(&mut self, nodes: &[Node], n: usize) {
        let node = &nodes[n];
        let i = n - self.base;
        let area = node.half_area().max(0.0);
        if node.is_leaf() {
            let (kind, count) = (node.meta >> KIND_SHIFT, node.prim_count() as u32);
            self.single[i] = Some((kind, node.index, count));
            let c = area * leaf_cost(kind, count);
            self.cost[i] = [c; N];
            self.leaf[i] = Some((node.index, node.meta));
            return;
        }
        let (l, r) = (
            node.index as usize - self.base,
            node.index as usize + 1 - self.base,
        );
        self.single[i] = match (self.single[l], self.single[r]) {
            (Some((kl, fl, cl)), Some((kr, _, cr))) if kl == kr => Some((kl, fl, cl + cr)),
            _ => None,
        };
        // Best split of `j` slots between the two children, for j = 2..=N.
        let mut best_split = [(f32::INFINITY, 1u8); N];
        for (j, best) in best_split.iter_mut().enumerate().skip(1) {
            for k in 1..=j {
                let c = self.cost[l][k - 1] + self.cost[r][j - k];
                if c < best.0 {
                    *best = (c, k as u8);
                }
            }
        }
        let (split_cost, k_inner) = best_split[N - 1];
        let inner = area * COST_NODE + split_cost;
        let as_leaf = match self.single[i] {
            Some((kind, first, count)) if count <= MAX_LEAF => Some((
                area * leaf_cost(kind, count),
                first,
                count | (kind << KIND_SHIFT),
            )),
            _ => None,
        };
        self.inner_split[i] = k_inner;
        let one = match as_leaf {
            Some((c, first, meta)) if c <= inner => {
                self.leaf[i] = Some((first, meta));
                c
            }
            _ => inner,
        };
        self.cost[i][0] = one;
        for (j, &(c, k)) in best_split.iter().enumerate().skip(1) {
            if c < one {
                self.cost[i][j] = c;
                self.split[i][j] = k;
            } else {
                self.cost[i][j] = one;
            }
        }
    }
}

/// Cost of a leaf of `count` primitives of `kind`, per unit of area.
fn leaf_cost(kind: u32, count: u32) -> f32 {
    if kind == TRIANGLE {
        COST_PACKET * count.div_ceil(4) as f32
    } else if kind == INSTANCE {
        COST_INSTANCE * count as f32
    } else {
        COST_OTHER * count as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaf(min: [f32; 3], max: [f32; 3], index: u32, count: u32) -> Node {
        Node {
            min,
            meta: count | (TRIANGLE << KIND_SHIFT),
            max,
            index,
        }
    }

    fn inner(min: [f32; 3], max: [f32; 3], first_child: u32) -> Node {
        Node {
            min,
            meta: 0,
            max,
            index: first_child,
        }
    }

    /// Root over (inner A over two leaves of two triangles, leaf B of `MAX_LEAF` triangles,
    /// so the root holds too many to be a leaf itself): A as one leaf costs area(A) * 1
    /// packet; as a wide node area(A) + 2 * area(leaf) packets, so A becomes a leaf of the
    /// four triangles, first at A's first leaf.
    #[test]
    fn merges_a_subtree_into_one_packet_when_cheaper() {
        let nodes = vec![
            inner([0.0; 3], [3.0; 3], 1),
            inner([0.0; 3], [1.0; 3], 3),
            leaf([2.0; 3], [3.0; 3], 4, MAX_LEAF),
            leaf([0.0; 3], [0.5, 1.0, 1.0], 0, 2),
            leaf([0.5, 0.0, 0.0], [1.0; 3], 2, 2),
        ];
        let plan = Plan::<4>::new(&nodes, &Parts::whole(nodes.len()));
        let (kids, k) = plan.children(&nodes, 0);
        assert_eq!(k, 2);
        assert_eq!(kids[0].node, 1);
        assert_eq!(kids[0].leaf, Some((0, 4 | (TRIANGLE << KIND_SHIFT))));
        assert_eq!(kids[1].leaf, Some((4, MAX_LEAF | (TRIANGLE << KIND_SHIFT))));
        // Root cost: its area (27 half-area) + area(A) * 1 packet + area(B) * its packets
        // (half areas 3, 3).
        let b_packets = MAX_LEAF.div_ceil(4) as f32;
        let expected = 27.0 * COST_NODE + 3.0 * COST_PACKET + 3.0 * b_packets * COST_PACKET;
        assert_eq!(plan.cost[0][0], expected);
    }

    /// A chain of inner nodes with leaves of `MAX_LEAF + 1` triangles (above the merge
    /// limit): the programme must open the chain into one wide node of four leaf children, the least
    /// cost (one node test) and what no merge can beat.
    #[test]
    fn opens_inner_children_up_to_the_width() {
        let n = MAX_LEAF + 1;
        let big = |i: u32| leaf([i as f32; 3], [i as f32 + 1.0; 3], n * i, n);
        let nodes = vec![
            inner([0.0; 3], [4.0; 3], 1),
            inner([0.0; 3], [3.0; 3], 3),
            big(3),
            inner([0.0; 3], [2.0; 3], 5),
            big(2),
            big(0),
            big(1),
        ];
        let plan = Plan::<4>::new(&nodes, &Parts::whole(nodes.len()));
        let (kids, k) = plan.children(&nodes, 0);
        assert_eq!(k, 4);
        let mut leaves: Vec<u32> = kids[..k].iter().map(|c| c.leaf.unwrap().0).collect();
        leaves.sort();
        assert_eq!(leaves, [0, n, 2 * n, 3 * n]);
    }
}
