//! Eye rays in batches: all traced (their vertices prefetched), then all shaded.

use super::{Sample, Tracer};
use crate::reflection::clamp_color;
use crate::stats::RayStats;
use whitted_accel::{Hit, Ray};
use whitted_scene::Mesh;

/// Eye rays traced before any of them is shaded, in [`Tracer::trace_primaries`]: enough for
/// the hits' memory loads to overlap and for the traversal loop to run long between shading
/// runs, few enough that the hits and the lanes' samples stay in L1 (256 x 36 + 256 x 28
/// bytes). It was at least as fast as 64 and 1024 on the bench's five scenes (figures in
/// docs/performance.md, "Why the renderer is built this way").
pub(super) const BATCH: usize = 256;

/// Vertex data beyond which [`Tracer::trace_primaries`] prefetches each hit's vertices while
/// tracing: about a last-level cache share. Below it the data stays cached and the
/// prefetches are only instructions: they pay on meshes larger than the caches, not on small
/// ones (docs/performance.md, "Why the renderer is built this way").
pub(super) const LARGE_MESH_BYTES: usize = 8 << 20;

/// How many hits apart [`Tracer::trace_primaries`] prefetches a hit's indices and its
/// vertices (the batch's last few get theirs once it is traced): a few traversals cover a
/// load from memory.
const PREFETCH_AHEAD: usize = 8;

impl<'s> Tracer<'s> {
    /// [`Tracer::trace_primary`] of every ray in `rays`, in order, handing each sample to
    /// `out(index, sample)`: the same samples and counts, in batches.
    ///
    /// [`BATCH`] rays are traced, each hit's vertex indices prefetched (and, on meshes
    /// larger than [`LARGE_MESH_BYTES`], the vertices of the hit [`PREFETCH_AHEAD`] rays
    /// back, whose indices have had time to arrive), then the batch is shaded. Shading a mesh
    /// hit reads its indices, then the vertices they name: on meshes larger than the caches,
    /// misses the traversal never had. Batched, they overlap one another and the shading of
    /// other hits instead of waiting behind a traversal each, and the traversal and shading
    /// loops each keep their own code and branch history warm.
    ///
    /// In a [`Tracer::is_local_only`] scene the batch is shaded without the work only
    /// spawned rays need (error bounds, shadow-ray origins, the recursion), its diffuse
    /// hits a group at a time in SIMD lanes where the scene allows (see `tracer/lanes.rs`).
    pub fn trace_primaries(
        &self,
        rays: &[Ray],
        stats: &mut RayStats,
        out: impl FnMut(usize, Sample),
    ) {
        // Decided once per call, so no loop tests it per ray.
        if self.local_only {
            self.batches::<true>(rays, stats, out);
        } else {
            self.batches::<false>(rays, stats, out);
        }
    }

    /// [`Tracer::trace_primaries`]' loop; `LOCAL` is [`Tracer::local_only`]'s value.
    #[inline(always)]
    pub(super) fn batches<const LOCAL: bool>(
        &self,
        rays: &[Ray],
        stats: &mut RayStats,
        mut out: impl FnMut(usize, Sample),
    ) {
        let mut hits: [Option<Hit>; BATCH] = [None; BATCH];
        for (b, batch) in rays.chunks(BATCH).enumerate() {
            for k in 0..batch.len() {
                stats.eye += 1;
                self.closest_visible_into(&batch[k], &mut hits[k]);
                if let Some(hit) = &hits[k] {
                    self.prefetch_indices(hit);
                }
                // The vertices of a hit whose indices had a few traversals to arrive, where
                // they are likely to be out of the caches.
                if self.large_meshes {
                    if let Some(Some(earlier)) = k.checked_sub(PREFETCH_AHEAD).map(|j| &hits[j]) {
                        self.prefetch_vertices(earlier);
                    }
                }
            }
            let hits = &hits[..batch.len()];
            if self.large_meshes {
                let tail = hits.len().saturating_sub(PREFETCH_AHEAD);
                for hit in hits[tail..].iter().flatten() {
                    self.prefetch_vertices(hit);
                }
            }
            if let Some(setup) = &self.lane_setup {
                let base = b * BATCH;
                let out = |k, s| out(base + k, s);
                if LOCAL {
                    self.shade_lanes::<false>(setup, batch, hits, stats, out);
                } else {
                    self.shade_lanes::<true>(setup, batch, hits, stats, out);
                }
                continue;
            }
            for (k, (ray, hit)) in batch.iter().zip(hits).enumerate() {
                let sample = if LOCAL {
                    self.shade_local(ray, *hit, stats)
                } else {
                    self.shade_primary(ray, *hit, stats)
                };
                out(b * BATCH + k, sample);
            }
        }
    }

    /// [`Tracer::shade_primary`] for a [`Tracer::is_local_only`] scene: the same sample (a
    /// unit test pins every bit), without the work only spawned rays need.
    #[inline(always)]
    pub(super) fn shade_local(&self, ray: &Ray, hit: Option<Hit>, stats: &mut RayStats) -> Sample {
        let Some(hit) = hit else {
            return self.missed();
        };
        stats.eye_hits += 1;
        let surface = self.surface_with::<false>(ray, &hit);
        // `shade` with shadows off asks no visibility and spawns nothing.
        let color = self.shade(
            ray,
            &hit,
            &surface,
            true,
            self.eye_differential.as_ref(),
            stats,
        );
        Sample {
            color: clamp_color(color),
            depth: hit.t * ray.dir.length(),
            normal: surface.shading,
        }
    }

    /// Starts loading the vertex indices of a mesh hit, the first thing shading it reads (a
    /// hint only: it changes no result; see [`Tracer::trace_primaries`]).
    #[inline]
    pub(super) fn prefetch_indices(&self, hit: &Hit) {
        // Two fields read alone: a hit just stored is not copied whole (see
        // `Accel::closest_hit_into`).
        if let Some((_, tri)) = self.mesh_triangle(hit.geom.0, hit.prim) {
            prefetch(tri);
        }
    }

    /// The mesh and vertex indices of triangle `prim` of object `geom`; `None` for analytic
    /// shapes (and, for the prefetches' sake, never a panic).
    #[inline]
    pub(super) fn mesh_triangle(&self, geom: u32, prim: u32) -> Option<(&'s Mesh, &'s [u32; 3])> {
        let mesh = Self::mesh_of(self.scene.objects.get(geom as usize)?)?;
        Some((mesh, mesh.indices.get(prim as usize)?))
    }

    /// Starts loading the positions and normals of a mesh hit's vertices (a hint, like
    /// [`Tracer::prefetch_indices`], whose loads this one waits for).
    #[inline]
    pub(super) fn prefetch_vertices(&self, hit: &Hit) {
        if let Some((mesh, tri)) = self.mesh_triangle(hit.geom.0, hit.prim) {
            for &i in tri {
                if let (Some(p), Some(n)) =
                    (mesh.positions.get(i as usize), mesh.normals.get(i as usize))
                {
                    prefetch(p);
                    prefetch(n);
                }
            }
        }
    }
}

/// Asks the CPU to start loading the cache line holding `value` (no effect on results; a no-op
/// off x86-64).
#[inline(always)]
fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch only hints the cache; the pointer comes from a live reference.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(value as *const T as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}
