//! A render's memory is the scene, the BVH and the framebuffer plus a bounded amount per
//! worker: it does not grow with the samples per pixel. Measured with a counting allocator
//! (the peak of live bytes during `render_into`), at 4 and at 2048 samples per pixel.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use whitted_accel::BuildOptions;
use whitted_render::{render_into, CameraRays, Framebuffer, RenderOptions};
use whitted_shade::Tracer;

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting the bytes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Peak live bytes above those live before, while rendering `width` x 1 pixels at `spp`.
fn peak_extra(tracer: &Tracer, camera: &CameraRays, fb: &mut Framebuffer, spp: u32) -> usize {
    let options = RenderOptions {
        samples: spp,
        threads: Some(1),
        ..RenderOptions::default()
    };
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    render_into(
        tracer,
        camera,
        fb,
        &options,
        &AtomicBool::new(false),
        |_, _| {},
    )
    .unwrap();
    PEAK.load(Ordering::Relaxed) - before
}

#[test]
fn peak_memory_is_the_same_at_4_and_2048_samples_per_pixel() {
    let scene = whitted_scene::default_scene();
    let width = 1024;
    let valid = scene.clone().validate().unwrap();
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&scene.camera, width, 1);
    let mut fb = Framebuffer::color_only(width, 1).unwrap();
    let few = peak_extra(&tracer, &camera, &mut fb, 4);
    let many = peak_extra(&tracer, &camera, &mut fb, 2048);
    eprintln!("peak above the framebuffer: {few} bytes at 4 spp, {many} at 2048 spp");
    // Holding a row's rays at 2048 spp would take 1024 x 2048 x 56 bytes (117 MB); what may
    // grow is the sample pattern and one sample row per worker (2048 x 32 bytes).
    assert!(
        many < few + (1 << 20),
        "{few} bytes at 4 spp, {many} at 2048 spp"
    );
    assert!(fb.color.iter().any(|c| c.max_element() > 0.1));
}
