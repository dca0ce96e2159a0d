//! Just enough OSMesa and OpenGL 1.x, through FFI, to draw a whitted `Scene`'s meshes with the
//! fixed-function pipeline: the same triangles, per-vertex normals, lights, materials and
//! gluLookAt + gluPerspective camera (both matrices computed here in f64 from the GLU man
//! pages; libGLU is not linked).

use std::os::raw::{c_double, c_float, c_int, c_uchar, c_uint, c_void};
use whitted_scene::{
    ColorControl, ColorMaterial, FaceMaterial, Filter, Scene, ShadingMode, Shape, Texture,
    TextureMap, Wrap,
};

type GLenum = c_uint;
type GLint = c_int;
type GLsizei = c_int;
type GLfloat = c_float;
type GLdouble = c_double;
type GLbitfield = c_uint;
type GLboolean = c_uchar;
type OSMesaContext = *mut c_void;

const GL_UNSIGNED_BYTE: GLenum = 0x1401;
const GL_FLOAT: GLenum = 0x1406;
const GL_RGBA: GLenum = 0x1908;
const GL_DEPTH_COMPONENT: GLenum = 0x1902;
const GL_TRIANGLES: GLenum = 0x0004;
const GL_COLOR_BUFFER_BIT: GLbitfield = 0x4000;
const GL_DEPTH_BUFFER_BIT: GLbitfield = 0x0100;
const GL_LIGHTING: GLenum = 0x0B50;
const GL_LIGHT0: GLenum = 0x4000;
const GL_DEPTH_TEST: GLenum = 0x0B71;
const GL_NORMALIZE: GLenum = 0x0BA1;
const GL_CULL_FACE: GLenum = 0x0B44;
const GL_DITHER: GLenum = 0x0BD0;
const GL_COLOR_MATERIAL: GLenum = 0x0B57;
const GL_AMBIENT: GLenum = 0x1200;
const GL_DIFFUSE: GLenum = 0x1201;
const GL_SPECULAR: GLenum = 0x1202;
const GL_POSITION: GLenum = 0x1203;
const GL_SPOT_DIRECTION: GLenum = 0x1204;
const GL_SPOT_EXPONENT: GLenum = 0x1205;
const GL_SPOT_CUTOFF: GLenum = 0x1206;
const GL_CONSTANT_ATTENUATION: GLenum = 0x1207;
const GL_LINEAR_ATTENUATION: GLenum = 0x1208;
const GL_QUADRATIC_ATTENUATION: GLenum = 0x1209;
const GL_EMISSION: GLenum = 0x1600;
const GL_SHININESS: GLenum = 0x1601;
const GL_AMBIENT_AND_DIFFUSE: GLenum = 0x1602;
const GL_BACK: GLenum = 0x0405;
const GL_FRONT_AND_BACK: GLenum = 0x0408;
const GL_LIGHT_MODEL_LOCAL_VIEWER: GLenum = 0x0B51;
const GL_LIGHT_MODEL_TWO_SIDE: GLenum = 0x0B52;
const GL_LIGHT_MODEL_AMBIENT: GLenum = 0x0B53;
const GL_FLAT: GLenum = 0x1D00;
const GL_SMOOTH: GLenum = 0x1D01;
const GL_MODELVIEW: GLenum = 0x1700;
const GL_PROJECTION: GLenum = 0x1701;
const GL_RENDERER: GLenum = 0x1F01;
const OSMESA_RGBA: GLenum = GL_RGBA;
const GL_UNSIGNED_SHORT: GLenum = 0x1403;
const GL_RGBA16: GLint = 0x805B;
const GL_TEXTURE_2D: GLenum = 0x0DE1;
const GL_TEXTURE_MAG_FILTER: GLenum = 0x2800;
const GL_TEXTURE_MIN_FILTER: GLenum = 0x2801;
const GL_TEXTURE_WRAP_S: GLenum = 0x2802;
const GL_TEXTURE_WRAP_T: GLenum = 0x2803;
const GL_TEXTURE_MAX_LEVEL: GLenum = 0x813D;
const GL_NEAREST: GLint = 0x2600;
const GL_LINEAR: GLint = 0x2601;
const GL_LINEAR_MIPMAP_LINEAR: GLint = 0x2703;
const GL_REPEAT: GLint = 0x2901;
const GL_CLAMP_TO_EDGE: GLint = 0x812F;
const GL_TEXTURE_ENV: GLenum = 0x2300;
const GL_TEXTURE_ENV_MODE: GLenum = 0x2200;
const GL_MODULATE: GLint = 0x2100;
const GL_UNPACK_ALIGNMENT: GLenum = 0x0CF5;
const GL_LIGHT_MODEL_COLOR_CONTROL: GLenum = 0x81F8;
const GL_SINGLE_COLOR: GLint = 0x81F9;
const GL_SEPARATE_SPECULAR_COLOR: GLint = 0x81FA;

#[link(name = "OSMesa")]
extern "C" {
    fn OSMesaCreateContextExt(
        format: GLenum,
        depth_bits: GLint,
        stencil_bits: GLint,
        accum_bits: GLint,
        sharelist: OSMesaContext,
    ) -> OSMesaContext;
    fn OSMesaMakeCurrent(
        ctx: OSMesaContext,
        buffer: *mut c_void,
        kind: GLenum,
        width: GLsizei,
        height: GLsizei,
    ) -> GLboolean;
    fn OSMesaDestroyContext(ctx: OSMesaContext);

    fn glGetString(name: GLenum) -> *const c_uchar;
    fn glViewport(x: GLint, y: GLint, w: GLsizei, h: GLsizei);
    fn glMatrixMode(mode: GLenum);
    fn glLoadMatrixd(m: *const GLdouble);
    fn glEnable(cap: GLenum);
    fn glDisable(cap: GLenum);
    fn glLightfv(light: GLenum, pname: GLenum, params: *const GLfloat);
    fn glLightf(light: GLenum, pname: GLenum, param: GLfloat);
    fn glLightModelfv(pname: GLenum, params: *const GLfloat);
    fn glLightModeli(pname: GLenum, param: GLint);
    fn glMaterialfv(face: GLenum, pname: GLenum, params: *const GLfloat);
    fn glMaterialf(face: GLenum, pname: GLenum, param: GLfloat);
    fn glShadeModel(mode: GLenum);
    fn glClearColor(r: GLfloat, g: GLfloat, b: GLfloat, a: GLfloat);
    fn glClearDepth(d: GLdouble);
    fn glClear(mask: GLbitfield);
    fn glBegin(mode: GLenum);
    fn glEnd();
    fn glNormal3f(x: GLfloat, y: GLfloat, z: GLfloat);
    fn glColor3f(r: GLfloat, g: GLfloat, b: GLfloat);
    fn glColorMaterial(face: GLenum, mode: GLenum);
    fn glVertex3f(x: GLfloat, y: GLfloat, z: GLfloat);
    fn glFinish();
    fn glGenTextures(n: GLsizei, textures: *mut c_uint);
    fn glDeleteTextures(n: GLsizei, textures: *const c_uint);
    fn glBindTexture(target: GLenum, texture: c_uint);
    fn glTexImage2D(
        target: GLenum,
        level: GLint,
        internal_format: GLint,
        w: GLsizei,
        h: GLsizei,
        border: GLint,
        format: GLenum,
        kind: GLenum,
        data: *const c_void,
    );
    fn glTexParameteri(target: GLenum, pname: GLenum, param: GLint);
    fn glTexEnvi(target: GLenum, pname: GLenum, param: GLint);
    fn glPixelStorei(pname: GLenum, param: GLint);
    fn glTexCoord2f(s: GLfloat, t: GLfloat);
    fn glReadPixels(
        x: GLint,
        y: GLint,
        w: GLsizei,
        h: GLsizei,
        format: GLenum,
        kind: GLenum,
        data: *mut c_void,
    );
}

/// What OSMesa drew, rows top-down (row 0 at the top, like whitted's framebuffer).
pub struct GlImage {
    /// RGBA bytes per pixel.
    pub rgba: Vec<[u8; 4]>,
    /// Window depth per pixel; 1.0 where nothing was drawn.
    pub depth: Vec<f32>,
    /// GL_RENDERER.
    pub renderer: String,
}

/// gluPerspective(fov_y, aspect, near, far), column-major.
pub fn perspective(fov_y_deg: f64, aspect: f64, near: f64, far: f64) -> [f64; 16] {
    let f = 1.0 / (fov_y_deg.to_radians() / 2.0).tan();
    let mut m = [0.0; 16];
    m[0] = f / aspect;
    m[5] = f;
    m[10] = (far + near) / (near - far);
    m[11] = -1.0;
    m[14] = 2.0 * far * near / (near - far);
    m
}

/// gluLookAt(eye, center, up), column-major: the rows s, u, -f, then a translation by -eye.
pub fn look_at(eye: [f64; 3], center: [f64; 3], up: [f64; 3]) -> [f64; 16] {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let norm = |a: [f64; 3]| {
        let l = dot(a, a).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let f = norm(sub(center, eye));
    let s = norm(cross(f, norm(up)));
    let u = cross(s, f);
    let mut m = [0.0; 16];
    for i in 0..3 {
        m[i * 4] = s[i];
        m[i * 4 + 1] = u[i];
        m[i * 4 + 2] = -f[i];
    }
    m[12] = -dot(s, eye);
    m[13] = -dot(u, eye);
    m[14] = dot(f, eye);
    m[15] = 1.0;
    m
}

fn rgba(v: glam::Vec3, a: f32) -> [f32; 4] {
    [v.x, v.y, v.z, a]
}

unsafe fn material(face: GLenum, m: &FaceMaterial) {
    glMaterialfv(face, GL_AMBIENT, rgba(m.ambient, 1.0).as_ptr());
    glMaterialfv(face, GL_DIFFUSE, rgba(m.diffuse, 1.0).as_ptr());
    glMaterialfv(face, GL_SPECULAR, rgba(m.specular, 1.0).as_ptr());
    glMaterialfv(face, GL_EMISSION, rgba(m.emission, 1.0).as_ptr());
    glMaterialf(face, GL_SHININESS, m.shininess);
}

/// Uploads `texture` with every level of its mipmap chain (16 bits a channel, as whitted
/// holds it) and sets `map`'s filter and wrap, GL_MODULATE, and GL_TEXTURE_2D on.
///
/// # Safety
/// A GL context must be current.
unsafe fn bind_texture(texture: &Texture, map: &TextureMap) -> c_uint {
    let mut name = 0;
    glGenTextures(1, &mut name);
    glBindTexture(GL_TEXTURE_2D, name);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    let mipmapped = map.filter == Filter::Mipmap;
    let levels = if mipmapped { texture.levels.len() } else { 1 };
    for (k, level) in texture.levels[..levels].iter().enumerate() {
        // whitted's rows run bottom to top, as GL's do.
        glTexImage2D(
            GL_TEXTURE_2D,
            k as GLint,
            GL_RGBA16,
            level.width as GLsizei,
            level.height as GLsizei,
            0,
            GL_RGBA,
            GL_UNSIGNED_SHORT,
            level.texels.as_ptr().cast(),
        );
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, levels as GLint - 1);
    let (min, mag) = match map.filter {
        Filter::Nearest => (GL_NEAREST, GL_NEAREST),
        Filter::Linear => (GL_LINEAR, GL_LINEAR),
        Filter::Mipmap => (GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR),
    };
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, min);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, mag);
    let wrap = match map.wrap {
        Wrap::Repeat => GL_REPEAT,
        Wrap::ClampToEdge => GL_CLAMP_TO_EDGE,
    };
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
    glEnable(GL_TEXTURE_2D);
    name
}

/// Draws `scene`'s meshes with OSMesa's fixed-function pipeline at the scene's image size.
/// `near` and `far` are the clip planes. Must not run on two threads at once.
pub fn render(scene: &Scene, near: f64, far: f64) -> GlImage {
    let (w, h) = (scene.image.width as usize, scene.image.height as usize);
    assert!(scene.lights.len() <= 8, "GL 1.x has 8 lights");
    let mut buffer = vec![0u8; w * h * 4];
    let mut rgba_out = vec![[0u8; 4]; w * h];
    let mut depth_out = vec![1.0f32; w * h];
    let renderer;
    // SAFETY: plain C calls on a context current on this thread; every pointer passed lives
    // through the call and points to as many elements as GL reads or writes.
    unsafe {
        let ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, std::ptr::null_mut());
        assert!(!ctx.is_null(), "OSMesaCreateContextExt failed");
        let ok = OSMesaMakeCurrent(
            ctx,
            buffer.as_mut_ptr().cast(),
            GL_UNSIGNED_BYTE,
            w as GLsizei,
            h as GLsizei,
        );
        assert!(ok != 0, "OSMesaMakeCurrent failed");
        let name = glGetString(GL_RENDERER);
        renderer = if name.is_null() {
            String::from("?")
        } else {
            std::ffi::CStr::from_ptr(name.cast())
                .to_string_lossy()
                .into_owned()
        };

        let cam = &scene.camera;
        glViewport(0, 0, w as GLsizei, h as GLsizei);
        glMatrixMode(GL_PROJECTION);
        let p = perspective(f64::from(cam.fov_y), w as f64 / h as f64, near, far);
        glLoadMatrixd(p.as_ptr());
        glMatrixMode(GL_MODELVIEW);
        let v = look_at(
            cam.eye.as_dvec3().to_array(),
            cam.look_at.as_dvec3().to_array(),
            cam.up.as_dvec3().to_array(),
        );
        glLoadMatrixd(v.as_ptr());

        let bg = scene.image.background;
        glClearColor(bg.x, bg.y, bg.z, 1.0);
        glClearDepth(1.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_DEPTH_TEST);
        glDisable(GL_CULL_FACE);
        glDisable(GL_DITHER);
        glDisable(GL_COLOR_MATERIAL);
        glEnable(GL_NORMALIZE);
        glEnable(GL_LIGHTING);

        let lighting = &scene.lighting;
        glLightModelfv(GL_LIGHT_MODEL_AMBIENT, rgba(lighting.ambient, 1.0).as_ptr());
        glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, lighting.local_viewer as GLint);
        glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, lighting.two_sided as GLint);
        glLightModeli(
            GL_LIGHT_MODEL_COLOR_CONTROL,
            match lighting.color_control {
                ColorControl::Single => GL_SINGLE_COLOR,
                ColorControl::Separate => GL_SEPARATE_SPECULAR_COLOR,
            },
        );

        // Positions and spot directions with the view matrix current: world space.
        for (i, l) in scene.lights.iter().enumerate() {
            let id = GL_LIGHT0 + i as GLenum;
            glEnable(id);
            glLightfv(id, GL_AMBIENT, rgba(l.ambient, 1.0).as_ptr());
            glLightfv(id, GL_DIFFUSE, rgba(l.diffuse, 1.0).as_ptr());
            glLightfv(id, GL_SPECULAR, rgba(l.specular, 1.0).as_ptr());
            glLightfv(id, GL_POSITION, l.position.to_array().as_ptr());
            glLightfv(id, GL_SPOT_DIRECTION, l.spot_direction.to_array().as_ptr());
            glLightf(id, GL_SPOT_EXPONENT, l.spot_exponent);
            glLightf(id, GL_SPOT_CUTOFF, l.spot_cutoff);
            glLightf(id, GL_CONSTANT_ATTENUATION, l.attenuation[0]);
            glLightf(id, GL_LINEAR_ATTENUATION, l.attenuation[1]);
            glLightf(id, GL_QUADRATIC_ATTENUATION, l.attenuation[2]);
        }
        glShadeModel(match lighting.shading {
            ShadingMode::Flat | ShadingMode::FlatProvoking => GL_FLAT,
            ShadingMode::Gouraud | ShadingMode::Phong => GL_SMOOTH,
        });

        for object in &scene.objects {
            let Shape::Mesh(mesh) = &object.shape else {
                panic!("the parity suite draws meshes only");
            };
            let m = &scene.materials[object.material.0 as usize];
            material(GL_FRONT_AND_BACK, &m.front_face());
            if let Some(back) = &m.back {
                material(GL_BACK, back);
            }
            // Vertex colours through glColorMaterial, set after the materials: once enabled,
            // each glColor overwrites the chosen term of both faces.
            let color_mode = match m.color_material {
                _ if mesh.colors.is_empty() => None,
                ColorMaterial::None => None,
                ColorMaterial::Ambient => Some(GL_AMBIENT),
                ColorMaterial::Diffuse => Some(GL_DIFFUSE),
                ColorMaterial::Specular => Some(GL_SPECULAR),
                ColorMaterial::Emission => Some(GL_EMISSION),
                ColorMaterial::AmbientAndDiffuse => Some(GL_AMBIENT_AND_DIFFUSE),
            };
            if let Some(mode) = color_mode {
                glColorMaterial(GL_FRONT_AND_BACK, mode);
                glEnable(GL_COLOR_MATERIAL);
            }
            let texture = m.maps.diffuse.map(|map| {
                let t = bind_texture(&scene.textures[map.texture.0 as usize], &map);
                assert!(map.offset == glam::Vec2::ZERO && map.scale == glam::Vec2::ONE);
                t
            });
            glBegin(GL_TRIANGLES);
            for tri in &mesh.indices {
                for &i in tri {
                    let n = mesh.normals[i as usize];
                    let p = mesh.positions[i as usize];
                    if color_mode.is_some() {
                        let c = mesh.colors[i as usize];
                        glColor3f(c.x, c.y, c.z);
                    }
                    if texture.is_some() {
                        let uv = mesh.uvs[i as usize];
                        glTexCoord2f(uv.x, uv.y);
                    }
                    glNormal3f(n.x, n.y, n.z);
                    glVertex3f(p.x, p.y, p.z);
                }
            }
            glEnd();
            glDisable(GL_COLOR_MATERIAL);
            if let Some(t) = texture {
                glDisable(GL_TEXTURE_2D);
                glDeleteTextures(1, &t);
            }
        }
        glFinish();

        let mut bytes = vec![0u8; w * h * 4];
        glReadPixels(
            0,
            0,
            w as GLsizei,
            h as GLsizei,
            GL_RGBA,
            GL_UNSIGNED_BYTE,
            bytes.as_mut_ptr().cast(),
        );
        let mut depth = vec![0f32; w * h];
        glReadPixels(
            0,
            0,
            w as GLsizei,
            h as GLsizei,
            GL_DEPTH_COMPONENT,
            GL_FLOAT,
            depth.as_mut_ptr().cast(),
        );
        glFinish();
        OSMesaDestroyContext(ctx);
        // GL's row 0 is the bottom one.
        for y in 0..h {
            let src = (h - 1 - y) * w;
            for x in 0..w {
                let s = (src + x) * 4;
                rgba_out[y * w + x] = [bytes[s], bytes[s + 1], bytes[s + 2], bytes[s + 3]];
                depth_out[y * w + x] = depth[src + x];
            }
        }
    }
    drop(buffer);
    GlImage {
        rgba: rgba_out,
        depth: depth_out,
        renderer,
    }
}
