//! Recording the rays a render casts, by kind, so a benchmark can replay them through the
//! bare BVH queries and weigh the whole render against its traversal alone.

use super::Tracer;
use std::sync::{Arc, Mutex};
use whitted_accel::Ray;

/// What a BVH query was cast for. Every query the tracer makes is one of these; a ray that
/// passes through a surface (an inside-only shape, a cut-out texel, glass on a filtered
/// shadow ray) and goes on is a new query of the same kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayKind {
    /// Closest hit of an eye ray.
    Eye,
    /// Occlusion query of a shadow ray toward a light (opaque scenes).
    Shadow,
    /// A shadow ray that looks through transparent surfaces or cut-outs: one walk over
    /// every surface on its segment ([`whitted_accel::Accel::each_hit`]), stopped at the
    /// first that blocks the light.
    ShadowFiltered,
    /// Closest hit of a mirror-reflection ray.
    Reflection,
    /// Closest hit of a refraction ray.
    Refraction,
}

impl RayKind {
    /// Every kind, in the order [`RayLog::rays`] reports them.
    pub const ALL: [RayKind; 5] = [
        RayKind::Eye,
        RayKind::Shadow,
        RayKind::ShadowFiltered,
        RayKind::Reflection,
        RayKind::Refraction,
    ];

    /// The kind's name in reports: `eye`, `shadow`, `shadow_filtered`, `reflection`,
    /// `refraction`.
    pub fn name(self) -> &'static str {
        match self {
            RayKind::Eye => "eye",
            RayKind::Shadow => "shadow",
            RayKind::ShadowFiltered => "shadow_filtered",
            RayKind::Reflection => "reflection",
            RayKind::Refraction => "refraction",
        }
    }

    /// The BVH query the kind is cast (and replayed) as.
    pub fn query(self) -> Query {
        match self {
            RayKind::Shadow => Query::Occluded,
            RayKind::ShadowFiltered => Query::EachHit,
            RayKind::Eye | RayKind::Reflection | RayKind::Refraction => Query::Closest,
        }
    }
}

/// The three BVH queries a tracer makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    /// [`whitted_accel::Accel::closest_hit`].
    Closest,
    /// [`whitted_accel::Accel::occluded`].
    Occluded,
    /// [`whitted_accel::Accel::each_hit`].
    EachHit,
}

/// The rays queried through a tracer that records ([`Tracer::record_into`]), in the order
/// they were cast, one list per [`RayKind`]. Appending takes a lock, so record on one
/// thread to keep a render's order (and for speed); the render itself is unchanged.
#[derive(Debug)]
pub struct RayLog {
    limit: usize,
    state: Mutex<LogState>,
}

#[derive(Debug, Default)]
struct LogState {
    rays: [Vec<Ray>; RayKind::ALL.len()],
    /// Per [`RayKind::ShadowFiltered`] ray: the visit at which the render stopped its walk.
    stops: Vec<Option<u32>>,
    len: usize,
    overflowed: bool,
}

impl RayLog {
    /// A log that keeps at most `limit` rays in all (32 bytes each); past it, rays are
    /// dropped and [`RayLog::overflowed`] says so.
    pub fn new(limit: usize) -> RayLog {
        RayLog {
            limit,
            state: Mutex::new(LogState::default()),
        }
    }

    /// Whether a ray was dropped because the log was full.
    pub fn overflowed(&self) -> bool {
        self.lock().overflowed
    }

    /// The rays of `kind` recorded so far, in the order they were cast.
    pub fn rays(&self, kind: RayKind) -> Vec<Ray> {
        self.lock().rays[kind as usize].clone()
    }

    /// Per ray of [`RayLog::rays`]`(RayKind::ShadowFiltered)`: after how many surfaces the
    /// render's walk stopped (the light blocked), or `None` where it walked the whole
    /// segment. A replay that stops at the same visit walks the tree as the render did.
    pub fn stops(&self) -> Vec<Option<u32>> {
        self.lock().stops.clone()
    }

    /// Rays recorded so far, of every kind.
    pub fn len(&self) -> usize {
        self.lock().len
    }

    /// Whether no ray has been recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, LogState> {
        // A poisoned log only means a recording thread panicked; its rays are still whole.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn push(&self, kind: RayKind, ray: &Ray, stop: Option<u32>) {
        let mut state = self.lock();
        if state.len >= self.limit {
            state.overflowed = true;
            return;
        }
        state.len += 1;
        state.rays[kind as usize].push(*ray);
        if kind == RayKind::ShadowFiltered {
            state.stops.push(stop);
        }
    }
}

impl<'s> Tracer<'s> {
    /// Records every BVH query this tracer makes from now on into `log` (`None` stops).
    /// The samples are unchanged; a tracer that does not record pays one predicted branch
    /// per query.
    pub fn record_into(&mut self, log: Option<Arc<RayLog>>) {
        self.log = log;
    }

    /// Appends `ray` to the log, where the tracer records.
    #[inline(always)]
    pub(super) fn record(&self, kind: RayKind, ray: &Ray) {
        if let Some(log) = &self.log {
            push_cold(log, kind, ray, None);
        }
    }

    /// Appends a [`RayKind::ShadowFiltered`] walk and where it stopped, where the tracer
    /// records.
    #[inline(always)]
    pub(super) fn record_walk(&self, ray: &Ray, stop: Option<u32>) {
        if let Some(log) = &self.log {
            push_cold(log, RayKind::ShadowFiltered, ray, stop);
        }
    }
}

/// Out of line: the tracers that render never take this path.
#[cold]
#[inline(never)]
fn push_cold(log: &RayLog, kind: RayKind, ray: &Ray, stop: Option<u32>) {
    log.push(kind, ray, stop);
}
