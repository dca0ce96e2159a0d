//! Ray counters, kept per worker and summed exactly.

/// How many rays of each kind were cast, in the SPD's sense: every ray cast counts, whether it hit
/// or not.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Eye (primary) rays cast.
    pub eye: u64,
    /// Eye rays that hit something.
    pub eye_hits: u64,
    /// Shadow rays cast.
    pub shadow: u64,
    /// Reflection rays cast.
    pub reflection: u64,
    /// Refraction rays cast.
    pub refraction: u64,
    /// Reflection and refraction rays not cast because their weight fell below the adaptive
    /// depth threshold (Hall and Greenberg 1983).
    pub adaptive_saved: u64,
    /// Reflection and refraction rays not cast because their eye ray's tree had already cast
    /// [`MAX_TREE_RAYS`](crate::MAX_TREE_RAYS): a tree whose weight cannot fall (kr = kt = 1
    /// between two glass surfaces) would otherwise double with every level.
    pub budget_cut: u64,
}

impl RayStats {
    /// Adds `other`'s counts to these.
    #[inline]
    pub fn add(&mut self, other: &RayStats) {
        self.eye += other.eye;
        self.eye_hits += other.eye_hits;
        self.shadow += other.shadow;
        self.reflection += other.reflection;
        self.refraction += other.refraction;
        self.adaptive_saved += other.adaptive_saved;
        self.budget_cut += other.budget_cut;
    }

    /// All rays cast, of every kind.
    pub fn total(&self) -> u64 {
        self.eye + self.shadow + self.reflection + self.refraction
    }
}
