//! OBJ smoothing groups (`s N`, `s off`), which tobj ignores: in a file with `s` statements
//! and no `vn`, each face corner gets the normal of its vertex averaged (angle-weighted, as
//! [`crate::compute_vertex_normals`] does) over the faces of its own group only, and faces in
//! group `off` or `0` (the default before the first `s`) their facet normal. The normals are
//! handed to tobj as `vn` statements, so it splits vertices where groups meet.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

use crate::polygon::newell_normal;

/// One face as the scan read it: its 0-based line, its group (0: off), its corners'
/// 0-based vertex indices.
#[derive(Debug)]
pub(crate) struct GroupedFace {
    pub(crate) line: usize,
    pub(crate) group: u32,
    pub(crate) vertices: Vec<usize>,
}

/// The `vn` statements to add and each face's corner normals (1-based `vn` indices), by line.
#[derive(Debug, Default)]
pub(crate) struct GroupNormals {
    pub(crate) normals: Vec<Vec3>,
    pub(crate) corners: Vec<(usize, Vec<u32>)>,
}

/// The corner normals of `faces` over `positions`.
pub(crate) fn group_normals(positions: &[Vec3], faces: &[GroupedFace]) -> GroupNormals {
    let mut out = GroupNormals::default();
    let mut sums: Vec<DVec3> = Vec::new();
    let mut slot: HashMap<(usize, u32), usize> = HashMap::new();
    let mut pending = Vec::with_capacity(faces.len());
    for face in faces {
        let points: Vec<Vec3> = face.vertices.iter().map(|&v| positions[v]).collect();
        let facet = newell_normal(&points).as_dvec3().normalize_or(DVec3::Z);
        if face.group == 0 {
            sums.push(facet);
            let k = sums.len() - 1;
            pending.push((face.line, vec![k; points.len()]));
            continue;
        }
        let n = points.len();
        let mut corners = Vec::with_capacity(n);
        for (c, &v) in face.vertices.iter().enumerate() {
            let p = points[c].as_dvec3();
            let a = (points[(c + n - 1) % n].as_dvec3() - p).normalize_or_zero();
            let b = (points[(c + 1) % n].as_dvec3() - p).normalize_or_zero();
            let angle = a.dot(b).clamp(-1.0, 1.0).acos();
            let k = *slot.entry((v, face.group)).or_insert_with(|| {
                sums.push(DVec3::ZERO);
                sums.len() - 1
            });
            sums[k] += facet * angle;
            corners.push(k);
        }
        pending.push((face.line, corners));
    }
    out.normals = sums
        .iter()
        .map(|s| s.normalize_or(DVec3::Z).as_vec3())
        .collect();
    out.corners = pending
        .into_iter()
        .map(|(line, ks)| (line, ks.into_iter().map(|k| k as u32 + 1).collect()))
        .collect();
    out
}

/// A face corner token (`v`, `v/vt`, `v/vt/`) with the `vn` index `normal`.
pub(crate) fn with_normal(corner: &str, normal: u32) -> String {
    let mut parts = corner.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next().unwrap_or("");
    format!("{v}/{vt}/{normal}")
}
