//! The same rays through Embree 3 (Debian's `libembree-dev`, 3.13), for `whitted bench
//! traversal --embree` (cargo feature `embree`). A minimal hand-written FFI: only what a
//! triangle scene and single-ray queries need. Nothing here reaches the library crates.
//!
//! Embree gets every triangle mesh as one `RTC_GEOMETRY_TYPE_TRIANGLE` geometry with its
//! default scene flags and build quality (medium), and every shared mesh as a child scene
//! placed by one `RTC_GEOMETRY_TYPE_INSTANCE` geometry per instance (its two-level scene);
//! spheres and cones are not sent, so the comparison refuses scenes that have them.

use super::{mrays, timed, timed_cpu, EmbreeReport};
use crate::failure::{bad_input, Failure};
use rayon::prelude::*;
use std::collections::HashMap;
use std::ffi::c_void;
use std::sync::Arc;
use std::time::Instant;
use whitted_accel::Ray;
use whitted_scene::{Scene, Shape};

#[allow(non_camel_case_types)]
type RTCDevice = *mut c_void;
#[allow(non_camel_case_types)]
type RTCScene = *mut c_void;
#[allow(non_camel_case_types)]
type RTCGeometry = *mut c_void;

const RTC_GEOMETRY_TYPE_TRIANGLE: u32 = 0;
const RTC_GEOMETRY_TYPE_INSTANCE: u32 = 121;
const RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR: u32 = 0x9234;
const RTC_BUFFER_TYPE_INDEX: u32 = 0;
const RTC_BUFFER_TYPE_VERTEX: u32 = 1;
const RTC_FORMAT_UINT3: u32 = 0x5003;
const RTC_FORMAT_FLOAT3: u32 = 0x9003;
const RTC_INVALID_GEOMETRY_ID: u32 = u32::MAX;
const RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT: u32 = 0;

/// `struct RTCRay` (Embree 3).
#[repr(C, align(16))]
#[derive(Clone, Copy)]
struct RTCRay {
    org: [f32; 3],
    tnear: f32,
    dir: [f32; 3],
    time: f32,
    tfar: f32,
    mask: u32,
    id: u32,
    flags: u32,
}

/// `struct RTCHit` with `RTC_MAX_INSTANCE_LEVEL_COUNT == 1` (Debian's build).
#[repr(C, align(16))]
#[derive(Clone, Copy)]
struct RTCHit {
    ng: [f32; 3],
    u: f32,
    v: f32,
    prim_id: u32,
    geom_id: u32,
    inst_id: [u32; 1],
}

#[repr(C)]
#[derive(Clone, Copy)]
struct RTCRayHit {
    ray: RTCRay,
    hit: RTCHit,
}

/// `struct RTCIntersectContext` with one instance level and `RTC_MIN_WIDTH == 0`.
#[repr(C)]
struct RTCIntersectContext {
    flags: u32,
    filter: *const c_void,
    inst_id: [u32; 1],
}

/// `RTC_SCENE_FLAG_ROBUST` of rtcore_scene.h.
const RTC_SCENE_FLAG_ROBUST: u32 = 1 << 2;

#[link(name = "embree3")]
extern "C" {
    fn rtcNewDevice(config: *const std::ffi::c_char) -> RTCDevice;
    fn rtcReleaseDevice(device: RTCDevice);
    fn rtcSetDeviceMemoryMonitorFunction(
        device: RTCDevice,
        monitor: Option<unsafe extern "C" fn(*mut c_void, isize, bool) -> bool>,
        user: *mut c_void,
    );
    fn rtcGetDeviceError(device: RTCDevice) -> u32;
    fn rtcNewScene(device: RTCDevice) -> RTCScene;
    fn rtcSetSceneFlags(scene: RTCScene, flags: u32);
    fn rtcReleaseScene(scene: RTCScene);
    fn rtcNewGeometry(device: RTCDevice, kind: u32) -> RTCGeometry;
    fn rtcReleaseGeometry(geometry: RTCGeometry);
    fn rtcSetNewGeometryBuffer(
        geometry: RTCGeometry,
        kind: u32,
        slot: u32,
        format: u32,
        byte_stride: usize,
        item_count: usize,
    ) -> *mut c_void;
    fn rtcCommitGeometry(geometry: RTCGeometry);
    fn rtcSetGeometryInstancedScene(geometry: RTCGeometry, scene: RTCScene);
    fn rtcSetGeometryTransform(
        geometry: RTCGeometry,
        time_step: u32,
        format: u32,
        xfm: *const c_void,
    );
    fn rtcAttachGeometry(scene: RTCScene, geometry: RTCGeometry) -> u32;
    fn rtcCommitScene(scene: RTCScene);
    fn rtcIntersect1(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit);
    fn rtcOccluded1(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay);
}

/// The header's inline `rtcInitIntersectContext`.
fn context() -> RTCIntersectContext {
    RTCIntersectContext {
        flags: RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT,
        filter: std::ptr::null(),
        inst_id: [RTC_INVALID_GEOMETRY_ID],
    }
}

/// A committed Embree scene; released on drop.
struct Device {
    device: RTCDevice,
    scene: RTCScene,
    /// The child scenes of instanced meshes.
    children: Vec<RTCScene>,
    /// What the device's memory monitor has counted (kept alive as long as the device).
    memory: Box<Memory>,
}

/// Bytes Embree has allocated on one device, as its memory monitor reports them: every
/// allocation and release of the BVH, its build's scratch and its copies of the vertex and
/// index buffers (Embree's own measure, `rtcSetDeviceMemoryMonitorFunction`).
#[derive(Default)]
struct Memory {
    current: std::sync::atomic::AtomicIsize,
    peak: std::sync::atomic::AtomicIsize,
}

/// The monitor callback: `bytes` is positive for an allocation, negative for a release;
/// called from Embree's build threads at once, so the counts are atomics.
unsafe extern "C" fn monitor(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    use std::sync::atomic::Ordering::Relaxed;
    // SAFETY: `user` is the device's boxed `Memory`, alive until after rtcReleaseDevice.
    let memory = unsafe { &*(user as *const Memory) };
    let now = memory.current.fetch_add(bytes, Relaxed) + bytes;
    memory.peak.fetch_max(now, Relaxed);
    true
}

// Embree scenes are safe to query from many threads once committed.
unsafe impl Send for Device {}
unsafe impl Sync for Device {}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: both handles came from rtcNew* and are released once.
        unsafe {
            rtcReleaseScene(self.scene);
            for &child in &self.children {
                rtcReleaseScene(child);
            }
            rtcReleaseDevice(self.device);
        }
    }
}

/// Attaches `mesh` to `scene` as one triangle geometry.
///
/// # Safety
/// `device` and `scene` must be live Embree handles of one device.
unsafe fn attach_mesh(device: RTCDevice, scene: RTCScene, mesh: &whitted_scene::Mesh) {
    // SAFETY: the caller's handles; the buffers are written within the sizes Embree
    // allocated for them.
    unsafe {
        let geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        let v = rtcSetNewGeometryBuffer(
            geom,
            RTC_BUFFER_TYPE_VERTEX,
            0,
            RTC_FORMAT_FLOAT3,
            12,
            mesh.positions.len(),
        ) as *mut f32;
        for (i, p) in mesh.positions.iter().enumerate() {
            v.add(3 * i).write(p.x);
            v.add(3 * i + 1).write(p.y);
            v.add(3 * i + 2).write(p.z);
        }
        let ix = rtcSetNewGeometryBuffer(
            geom,
            RTC_BUFFER_TYPE_INDEX,
            0,
            RTC_FORMAT_UINT3,
            12,
            mesh.indices.len(),
        ) as *mut u32;
        for (i, t) in mesh.indices.iter().enumerate() {
            for (k, &index) in t.iter().enumerate() {
                ix.add(3 * i + k).write(index);
            }
        }
        rtcCommitGeometry(geom);
        rtcAttachGeometry(scene, geom);
        rtcReleaseGeometry(geom);
    }
}

impl Device {
    /// `robust`: `RTC_SCENE_FLAG_ROBUST`, Embree's watertight mode (its conservative
    /// traversal and Pluecker triangle test), the fair match for our robust queries.
    fn build(scene: &Scene, threads: usize, robust: bool) -> Result<Device, Failure> {
        let config = std::ffi::CString::new(format!("threads={threads}")).expect("no NUL");
        // SAFETY: plain Embree 3 API calls with valid arguments; buffers are written within
        // the sizes Embree allocated for them.
        unsafe {
            let device = rtcNewDevice(config.as_ptr());
            if device.is_null() {
                return Err(Failure {
                    kind: crate::failure::Kind::Failed,
                    error: anyhow::anyhow!("embree: rtcNewDevice failed"),
                });
            }
            let memory = Box::<Memory>::default();
            rtcSetDeviceMemoryMonitorFunction(
                device,
                Some(monitor),
                &*memory as *const Memory as *mut c_void,
            );
            let rtc_scene = rtcNewScene(device);
            if robust {
                rtcSetSceneFlags(rtc_scene, RTC_SCENE_FLAG_ROBUST);
            }
            let mut this = Device {
                device,
                scene: rtc_scene,
                children: Vec::new(),
                memory,
            };
            // One child scene per shared mesh, each placed by RTC_GEOMETRY_TYPE_INSTANCE
            // geometries: Embree's two-level scene, against our instances.
            let mut children: HashMap<*const whitted_scene::Mesh, RTCScene> = HashMap::new();
            for object in &scene.objects {
                match &object.shape {
                    Shape::Mesh(mesh) => attach_mesh(device, rtc_scene, mesh),
                    Shape::Instance(instance) => {
                        let key = Arc::as_ptr(&instance.mesh);
                        let child = *children.entry(key).or_insert_with(|| {
                            let child = rtcNewScene(device);
                            if robust {
                                rtcSetSceneFlags(child, RTC_SCENE_FLAG_ROBUST);
                            }
                            attach_mesh(device, child, &instance.mesh);
                            rtcCommitScene(child);
                            this.children.push(child);
                            child
                        });
                        let geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
                        rtcSetGeometryInstancedScene(geom, child);
                        let xfm = instance.to_scene.to_cols_array();
                        rtcSetGeometryTransform(
                            geom,
                            0,
                            RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                            xfm.as_ptr() as *const c_void,
                        );
                        rtcCommitGeometry(geom);
                        rtcAttachGeometry(rtc_scene, geom);
                        rtcReleaseGeometry(geom);
                    }
                    Shape::Sphere(_) | Shape::Cone(_) => {
                        return Err(bad_input(
                            "--embree: only triangle meshes are compared (the scene has spheres or cones)",
                        ))
                    }
                }
            }
            rtcCommitScene(rtc_scene);
            let error = rtcGetDeviceError(device);
            if error != 0 {
                return Err(Failure {
                    kind: crate::failure::Kind::Failed,
                    error: anyhow::anyhow!("embree: device error {error}"),
                });
            }
            Ok(this)
        }
    }

    fn rtc_ray(r: &Ray) -> RTCRay {
        RTCRay {
            org: r.origin.to_array(),
            tnear: r.tmin,
            dir: r.dir.to_array(),
            time: 0.0,
            tfar: r.tmax,
            mask: u32::MAX,
            id: 0,
            flags: 0,
        }
    }

    fn closest(&self, rays: &[Ray], out: &mut [bool]) {
        rays.par_chunks(super::CHUNK)
            .zip(out.par_chunks_mut(super::CHUNK))
            .for_each(|(rays, out)| {
                let mut ctx = context();
                for (r, o) in rays.iter().zip(out) {
                    let mut rh = RTCRayHit {
                        ray: Self::rtc_ray(r),
                        hit: RTCHit {
                            ng: [0.0; 3],
                            u: 0.0,
                            v: 0.0,
                            prim_id: RTC_INVALID_GEOMETRY_ID,
                            geom_id: RTC_INVALID_GEOMETRY_ID,
                            inst_id: [RTC_INVALID_GEOMETRY_ID],
                        },
                    };
                    // SAFETY: committed scene, valid context and ray/hit.
                    unsafe { rtcIntersect1(self.scene, &mut ctx, &mut rh) };
                    *o = rh.hit.geom_id != RTC_INVALID_GEOMETRY_ID;
                }
            });
    }

    fn occluded(&self, rays: &[Ray], out: &mut [bool]) {
        rays.par_chunks(super::CHUNK)
            .zip(out.par_chunks_mut(super::CHUNK))
            .for_each(|(rays, out)| {
                let mut ctx = context();
                for (r, o) in rays.iter().zip(out) {
                    let mut ray = Self::rtc_ray(r);
                    // SAFETY: committed scene, valid context and ray.
                    unsafe { rtcOccluded1(self.scene, &mut ctx, &mut ray) };
                    *o = ray.tfar == f32::NEG_INFINITY;
                }
            });
    }
}

/// The rays the benchmark traced.
pub(crate) struct RaySets<'a> {
    pub primary: &'a [Ray],
    pub shadow: &'a [Ray],
    pub incoherent: Option<&'a [Ray]>,
}

/// Our structure, medians and counts on those rays.
pub(crate) struct Ours<'a> {
    pub accel: &'a whitted_accel::Accel,
    pub primary_hits: usize,
    pub shadow_blocked: usize,
    /// Bytes of our whole structure (each bottom level once).
    pub structure_bytes: usize,
    /// Closest and occluded seconds, hits and blocked count of the incoherent rays.
    pub incoherent: Option<(f64, f64, usize, usize)>,
}

/// Times `ours` and `embree` alternately, `repeat` rounds after one untimed round of each,
/// so that a slow spell of a shared machine hits both alike. Returns Embree's median wall
/// seconds, the median over rounds of (Embree's wall seconds / ours) and of the same ratio
/// in CPU seconds.
fn interleaved(repeat: usize, mut ours: impl FnMut(), mut embree: impl FnMut()) -> (f64, f64, f64) {
    ours();
    embree();
    let (mut e_wall, mut wall_ratio, mut cpu_ratio) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..repeat {
        let (o_w, o_c) = timed_cpu(1, &mut ours);
        let (e_w, e_c) = timed_cpu(1, &mut embree);
        e_wall.push(e_w);
        wall_ratio.push(e_w / o_w);
        cpu_ratio.push(if o_c > 0.0 { e_c / o_c } else { 0.0 });
    }
    (
        super::median(&mut e_wall),
        super::median(&mut wall_ratio),
        super::median(&mut cpu_ratio),
    )
}

/// Builds the Embree scene and times the same rays on the same pool, alternating with ours.
pub(crate) fn compare(
    scene: &Scene,
    pool: &rayon::ThreadPool,
    repeat: usize,
    rays: &RaySets,
    ours: &Ours,
    robust: bool,
) -> Result<EmbreeReport, Failure> {
    let start = Instant::now();
    let device = Device::build(scene, pool.current_num_threads(), robust)?;
    let build_s = start.elapsed().as_secs_f64();
    let load = |a: &std::sync::atomic::AtomicIsize| {
        a.load(std::sync::atomic::Ordering::Relaxed).max(0) as usize
    };
    let (bytes, peak_bytes) = (load(&device.memory.current), load(&device.memory.peak));
    let count = |v: &[bool]| v.iter().filter(|&&b| b).count();

    let mut hit = vec![false; rays.primary.len()];
    let mut our_t = vec![f32::NAN; rays.primary.len()];
    let (primary_s, primary_ratio, primary_ratio_cpu) = interleaved(
        repeat,
        || pool.install(|| super::closest_pass(ours.accel, rays.primary, &mut our_t)),
        || pool.install(|| device.closest(rays.primary, &mut hit)),
    );
    let primary_hits = count(&hit);
    let mut blocked = vec![false; rays.shadow.len()];
    let mut our_b = vec![false; rays.shadow.len()];
    let (shadow_s, shadow_ratio, shadow_ratio_cpu) = interleaved(
        repeat,
        || pool.install(|| super::occluded_pass(ours.accel, rays.shadow, &mut our_b)),
        || pool.install(|| device.occluded(rays.shadow, &mut blocked)),
    );
    let shadow_blocked = count(&blocked);
    let mut agree = primary_hits == ours.primary_hits && shadow_blocked == ours.shadow_blocked;
    let mut incoherent = (None, None);
    if let (Some(inc), Some((c_s, o_s, hits, occ))) = (rays.incoherent, ours.incoherent) {
        let mut h = vec![false; inc.len()];
        let e_c = timed(repeat, || pool.install(|| device.closest(inc, &mut h)));
        let e_hits = count(&h);
        let e_o = timed(repeat, || pool.install(|| device.occluded(inc, &mut h)));
        let e_occ = count(&h);
        agree &= e_hits == hits && e_occ == occ;
        incoherent = (Some(e_c / c_s), Some(e_o / o_s));
    }
    Ok(EmbreeReport {
        robust,
        build_s,
        bytes,
        peak_bytes,
        memory_ratio: ours.structure_bytes as f64 / bytes.max(1) as f64,
        primary_hits,
        primary_mrays: mrays(rays.primary.len(), primary_s),
        shadow_blocked,
        shadow_mrays: mrays(rays.shadow.len(), shadow_s),
        primary_ratio,
        shadow_ratio,
        primary_ratio_cpu,
        shadow_ratio_cpu,
        incoherent_closest_ratio: incoherent.0,
        incoherent_occluded_ratio: incoherent.1,
        counts_agree: agree,
    })
}
