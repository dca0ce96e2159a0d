//! The 8-wide layout: nodes of eight children tested with one AVX2 slab test, children in
//! octant order, traversed without sorting for occlusion rays.
//!
//! Child slots are assigned per node so that a ray whose direction lies in octant `o` (bit
//! `a` set when `dir[a] < 0`) visits slot `i ^ o` as its `i`-th child: slot `s` holds the
//! child nearest for rays of octant `s`, the one whose centre lies furthest against the
//! octant's diagonal (the slot ordering of Ylitie, Karras and Laine, "Efficient Incoherent
//! Ray Traversal on GPUs Through Compressed Wide BVHs", HPG 2017, section 3.2, assigned
//! greedily here instead of by auction). The front-to-back order is then approximate and
//! free: no distances are sorted. Closest-hit rays continue with the nearest hit child by
//! entry distance and push the rest in octant order (measured against a full sort and
//! against pure octant order: the full sort cost more than it culled on small scenes,
//! pure octant order lost on the 1.3M-triangle mesh).
//!
//! The node test is the conservative slab test of [`crate::bvh`] with the exit widening
//! folded into the per-ray inverse direction of the exit planes: `(p - o) * fl(inv * W)`.
//! The exit distance then carries four roundings (subtraction, reciprocal, the product with
//! `W`, the last product) against three for the entry distance, so `W = 1 + 2 gamma(4)`
//! (`>= (1 + eps)^3 / (1 - eps)^4`) keeps every box whose exact interval is non-empty.

use crate::bvh::{pop_in_reach, LeafRef, Node};
use crate::collapse::WideNode;
use crate::ray::PreparedRay;

/// An 8-wide node, children in octant order (see the module doc): four cache lines.
pub(crate) type Node8 = WideNode<8>;

/// Exit-distance widening with the factor folded into the inverse direction (module doc).
const SLAB_WIDEN8: f32 = {
    let eps = f32::EPSILON * 0.5;
    1.0 + 2.0 * (4.0 * eps / (1.0 - 4.0 * eps))
};

/// The lane indices that put slot `i ^ octant` in lane `i`: a hit mask permuted by them
/// (`vpermps`) and read with `movmskps` has its set bits, lowest first, listing the hit
/// slots in the visiting order of `octant`.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn visit_lanes(octant: usize) -> std::arch::x86_64::__m256i {
    use std::arch::x86_64::_mm256_setr_epi32;
    let o = octant as i32;
    _mm256_setr_epi32(o, 1 ^ o, 2 ^ o, 3 ^ o, 4 ^ o, 5 ^ o, 6 ^ o, 7 ^ o)
}

/// Collapses the binary tree into 8-wide nodes chosen by the SAH programme of
/// [`crate::collapse`], each node's children in octant order.
pub(crate) fn collapse(nodes: &[Node], parts: &crate::bvh::Parts) -> Vec<Node8> {
    crate::collapse::collapse::<8>(nodes, parts, |nodes, kids| {
        let mut ids = [0usize; 8];
        for (id, kid) in ids.iter_mut().zip(kids) {
            *id = kid.node;
        }
        octant_slots(nodes, &ids[..kids.len()])
    })
}

/// Slot of each child: greedily the cheapest (child, slot) pair first, where placing child
/// `c` in slot `s` costs `dot(centre(c) - centre(parent), diagonal(s))` and `diagonal(s)`
/// has component `a` equal to `-1` if bit `a` of `s` is set, else `+1` (the direction
/// octant `s` points into): slot `s` gets the child nearest for rays of octant `s`.
fn octant_slots(nodes: &[Node], kids: &[usize]) -> [usize; 8] {
    let centre = |n: &Node| [0, 1, 2].map(|a| 0.5 * (n.min[a] + n.max[a]));
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for &kid in kids {
        for a in 0..3 {
            lo[a] = lo[a].min(nodes[kid].min[a]);
            hi[a] = hi[a].max(nodes[kid].max[a]);
        }
    }
    let parent = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
    let mut cost = [[0.0f32; 8]; 8];
    for (c, &kid) in kids.iter().enumerate() {
        let p = centre(&nodes[kid]);
        for (s, cost) in cost[c].iter_mut().enumerate() {
            *cost = (0..3)
                .map(|a| {
                    let sign = if s & (1 << a) != 0 { -1.0 } else { 1.0 };
                    (p[a] - parent[a]) * sign
                })
                .sum();
        }
    }
    let mut slot_of = [usize::MAX; 8];
    let mut slot_taken = [false; 8];
    for _ in 0..kids.len() {
        let mut best: Option<(f32, usize, usize)> = None;
        for (c, row) in cost.iter().enumerate().take(kids.len()) {
            if slot_of[c] != usize::MAX {
                continue;
            }
            for (s, &x) in row.iter().enumerate() {
                if !slot_taken[s] && best.is_none_or(|b| x < b.0) {
                    best = Some((x, c, s));
                }
            }
        }
        // A free slot remains for every unplaced child: there are as many slots as children.
        let Some((_, c, s)) = best else { break };
        slot_of[c] = s;
        slot_taken[s] = true;
    }
    slot_of
}

/// Entries of the 8-wide traversal stack. A node pushes at most its children but one, so a
/// traversal holds at most the largest sum of `children - 1` over a root-to-node path
/// ([`stack_need`]); a tree needing more is traversed 4-wide (`bvh::finish`). 224 entries
/// (seven a level for 32 levels; the median-split fallback's trees need at most 7 x 30) keep
/// the traversal's whole frame under a 4 KiB page: with room for seven a level on every
/// level the binary tree may have, the frame was larger than a page, every call began with
/// a stack probe, and the traversal ran markedly slower inside the render than bare, by
/// amounts that moved with unrelated code (`docs/performance.md`).
pub(crate) const STACK8_SIZE: usize = 224;

/// The most entries a traversal of `wide` can hold on its stack: the largest sum, over a
/// path from the root, of each node's non-empty children minus one (the child it goes on
/// with is not pushed). Children always follow their parent in `wide`, so one backward
/// pass gives every node's worst path below it.
pub(crate) fn stack_need(wide: &[Node8]) -> usize {
    use std::cmp::Ordering::Greater;
    let mut need = vec![0usize; wide.len()];
    for i in (0..wide.len()).rev() {
        let n = &wide[i];
        // An empty slot has the empty box (`min = +inf > max = -inf`); a NaN box counts.
        let empty = |s: usize| n.planes[0][s].partial_cmp(&n.planes[3][s]) == Some(Greater);
        let present = (0..8).filter(|&s| !empty(s));
        let (mut children, mut below) = (0usize, 0usize);
        for s in present {
            children += 1;
            let c = n.index[s] as usize;
            if n.meta[s] == 0 && c > i && c < wide.len() {
                below = below.max(need[c]);
            }
        }
        need[i] = children.saturating_sub(1) + below;
    }
    need.first().copied().unwrap_or(0)
}

/// Stack traversal over the 8-wide nodes (the root node `wide[0]`; the binary root's box
/// has already been tested by the caller). `SORT`: visit hit children nearest first by
/// entry distance (closest-hit queries); otherwise in octant order (occlusion). `leaf` as
/// in [`crate::bvh::Bvh::traverse`].
///
/// # Safety
/// The CPU must support AVX2 (checked once when the layout is chosen).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn traverse<const SORT: bool, F: FnMut(LeafRef, &mut f32) -> bool>(
    wide: &[Node8],
    ray: &PreparedRay,
    mut tmax: f32,
    mut leaf: F,
) {
    use std::arch::x86_64::*;

    let neg = [
        ray.dir_neg_a.test(0) as usize,
        ray.dir_neg_a.test(1) as usize,
        ray.dir_neg_a.test(2) as usize,
    ];
    let octant = neg[0] | (neg[1] << 1) | (neg[2] << 2);
    let visit = visit_lanes(octant);
    let near = [3 * neg[0], 1 + 3 * neg[1], 2 + 3 * neg[2]];
    let far = [3 - 3 * neg[0], 4 - 3 * neg[1], 5 - 3 * neg[2]];
    let o = ray.origin_a;
    let inv = ray.inv_dir_a;
    let (ox, oy, oz) = (
        _mm256_set1_ps(o.x),
        _mm256_set1_ps(o.y),
        _mm256_set1_ps(o.z),
    );
    let (ix, iy, iz) = (
        _mm256_set1_ps(inv.x),
        _mm256_set1_ps(inv.y),
        _mm256_set1_ps(inv.z),
    );
    let (wx, wy, wz) = (
        _mm256_set1_ps(inv.x * SLAB_WIDEN8),
        _mm256_set1_ps(inv.y * SLAB_WIDEN8),
        _mm256_set1_ps(inv.z * SLAB_WIDEN8),
    );
    let tmin8 = _mm256_set1_ps(ray.tmin);

    // Uninitialised: entries `..sp` are always written before they are read.
    let mut stack = [std::mem::MaybeUninit::<(u32, u32, f32)>::uninit(); STACK8_SIZE];
    let mut sp = 0usize;
    let (mut index, mut meta) = (0u32, 0u32);
    loop {
        if meta != 0 {
            if leaf(LeafRef { index, meta }, &mut tmax) {
                return;
            }
        } else {
            // SAFETY: inner nodes only name nodes of `wide` (built by `collapse`).
            let n = unsafe { wide.get_unchecked(index as usize) };
            let p = &n.planes;
            let plane = |i: usize| _mm256_load_ps(p[i].as_ptr());
            let tnx = _mm256_mul_ps(_mm256_sub_ps(plane(near[0]), ox), ix);
            let tny = _mm256_mul_ps(_mm256_sub_ps(plane(near[1]), oy), iy);
            let tnz = _mm256_mul_ps(_mm256_sub_ps(plane(near[2]), oz), iz);
            let tfx = _mm256_mul_ps(_mm256_sub_ps(plane(far[0]), ox), wx);
            let tfy = _mm256_mul_ps(_mm256_sub_ps(plane(far[1]), oy), wy);
            let tfz = _mm256_mul_ps(_mm256_sub_ps(plane(far[2]), oz), wz);
            // Two levels of max and min, not chains of three and four: the node test is
            // the traversal's critical path, and the shorter chains gained on every scene
            // and ray kind (`docs/performance.md`).
            // `max_ps(x, acc)` / `min_ps(x, acc)` return `acc` when `x` is NaN (the slab
            // of a ray lying in a box plane is unbounded). Only `tmin` and `tmax` are never
            // NaN, so a NaN `z` slab also drops the `y` slab it is paired with: such a box
            // is then tested on fewer slabs, kept where it might have been culled, never
            // lost.
            let t_near = _mm256_max_ps(_mm256_max_ps(tny, tnz), _mm256_max_ps(tnx, tmin8));
            let t_far = _mm256_min_ps(
                _mm256_min_ps(tfy, tfz),
                _mm256_min_ps(tfx, _mm256_set1_ps(tmax)),
            );
            // Hit slots in octant order: bit i is slot `i ^ octant`, the lanes permuted in
            // a register rather than the mask through a table (a load on the critical path).
            let hit = _mm256_cmp_ps::<_CMP_LE_OQ>(t_near, t_far);
            let mut order = _mm256_movemask_ps(_mm256_permutevar8x32_ps(hit, visit)) as u32;
            if order != 0 {
                let first = order.trailing_zeros() as usize ^ octant;
                order &= order - 1;
                if order == 0 {
                    index = n.index[first];
                    meta = n.meta[first];
                    continue;
                }
                // Entry distances matter only where `tmax` shrinks: an occlusion ray's
                // never does, so it stores none and pops every entry unchecked.
                let mut tn = [0.0f32; 8];
                if SORT {
                    _mm256_storeu_ps(tn.as_mut_ptr(), t_near);
                }
                // Closest-hit rays continue with the nearest hit child (by entry distance;
                // the first in octant order on ties) and push the rest in octant order,
                // which is nearly front to back already: the near child culls the most,
                // a full sort measured slower. Occlusion rays keep octant order.
                let mut next = first;
                if SORT {
                    let mut rest = order;
                    while rest != 0 {
                        let i = rest.trailing_zeros() as usize ^ octant;
                        rest &= rest - 1;
                        if tn[i] < tn[next] {
                            next = i;
                        }
                    }
                    if next != first {
                        // `first` goes back among the pushed ones, `next` leaves them.
                        order |= 1 << (first ^ octant);
                        order &= !(1 << (next ^ octant));
                    }
                }
                // Push the others last-first, so they pop in octant order.
                while order != 0 {
                    let bit = 31 - order.leading_zeros();
                    order &= !(1 << bit);
                    let i = bit as usize ^ octant;
                    prefetch(wide, n.index[i], n.meta[i]);
                    stack[sp].write((n.index[i], n.meta[i], tn[i]));
                    sp += 1;
                }
                index = n.index[next];
                meta = n.meta[next];
                continue;
            }
        }
        let Some((i, m)) = pop_in_reach::<SORT>(&stack, &mut sp, tmax) else {
            return;
        };
        (index, meta) = (i, m);
    }
}

/// Starts loading a pushed inner node (all four cache lines: the box planes and the child
/// words), which a later pop will test: on meshes larger than the caches the pop otherwise
/// waits for memory.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn prefetch(wide: &[Node8], index: u32, meta: u32) {
    use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
    if meta == 0 {
        let p = wide.as_ptr().wrapping_add(index as usize) as *const i8;
        // SAFETY: prefetching has no effect on memory; `wrapping_add` keeps the pointer
        // arithmetic defined even for an index out of range (it never is).
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p);
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64));
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(128));
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(192));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn permuted_hit_masks_list_slots_in_octant_order() {
        use std::arch::x86_64::*;
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        #[target_feature(enable = "avx2")]
        unsafe fn order(m: usize, octant: usize) -> u32 {
            let lane = |s: i32| if m & (1 << s) != 0 { -1 } else { 0 };
            let hit = _mm256_castsi256_ps(_mm256_setr_epi32(
                lane(0),
                lane(1),
                lane(2),
                lane(3),
                lane(4),
                lane(5),
                lane(6),
                lane(7),
            ));
            _mm256_movemask_ps(_mm256_permutevar8x32_ps(hit, visit_lanes(octant))) as u32
        }
        for o in 0..8 {
            for m in 0..256 {
                // SAFETY: AVX2 was detected above.
                let mut bits = unsafe { order(m, o) };
                let mut slots = Vec::new();
                while bits != 0 {
                    slots.push(bits.trailing_zeros() as usize ^ o);
                    bits &= bits - 1;
                }
                let expected: Vec<usize> = (0..8)
                    .map(|i| i ^ o)
                    .filter(|&s| m & (1 << s) != 0)
                    .collect();
                assert_eq!(slots, expected);
            }
        }
    }

    #[test]
    fn widening_covers_four_roundings_against_three() {
        let eps = f64::from(f32::EPSILON) * 0.5;
        let need = (1.0 + eps).powi(3) / (1.0 - eps).powi(4);
        assert!(f64::from(SLAB_WIDEN8) >= need, "{SLAB_WIDEN8} < {need}");
    }

    #[test]
    fn octant_slots_put_the_nearest_child_first() {
        // Eight unit boxes at the corners of a cube: for each octant, the child in slot `o`
        // is the corner a ray of that octant enters first.
        let mut nodes = Vec::new();
        for c in 0..8 {
            let p = [0, 1, 2].map(|a| if c & (1 << a) != 0 { 2.0 } else { 0.0 });
            nodes.push(Node {
                min: p,
                meta: 1,
                max: p.map(|x| x + 1.0),
                index: c,
            });
        }
        let kids: Vec<usize> = (0..8).collect();
        let slots = octant_slots(&nodes, &kids);
        for (kid, &slot) in slots.iter().enumerate() {
            // Octant `slot` has negative components where its bits are set: its nearest
            // corner is the one with the high coordinate there, i.e. index `slot`.
            assert_eq!(kid, slot, "{slots:?}");
        }
    }
}
