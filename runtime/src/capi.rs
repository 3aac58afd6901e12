//! The C ABI (feature `capi`): `include/skytables.h` declares these.
//!
//! Every function checks its pointers (null gives an error return, never a
//! crash) and never unwinds; arrays are `float[3]` (x, y, z or the
//! channels). Frames and units as in the Rust API: planet-centred metres,
//! directions away from the viewer or toward the sun, W m⁻² sr⁻¹ per
//! channel (CIE XYZ), W m⁻², cd m⁻².

extern crate std;

use crate::load::Sky;
use crate::mapped::{MappedSky, OpenError};
use core::ffi::{CStr, c_char, c_int};
use glam::Vec3;
use std::boxed::Box;
use std::cell::RefCell;
use std::ffi::CString;
use std::vec::Vec;

/// Where an opened handle's bytes live.
enum Backing {
    Mapped(MappedSky),
    /// A copy of caller memory, 4-byte aligned, and the byte length.
    Owned {
        sky: Sky<'static>,
        _words: Vec<u32>,
        /// f16 tables widened to f32 (empty for an f32 file).
        _expanded: Vec<f32>,
    },
}

/// An opened table file (opaque to C).
pub struct SkyTables {
    backing: Backing,
}

impl SkyTables {
    fn sky(&self) -> Sky<'_> {
        match &self.backing {
            Backing::Mapped(m) => m.sky(),
            Backing::Owned { sky, .. } => *sky,
        }
    }
}

std::thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(message: &str) {
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = text);
}

/// Status codes.
const OK: c_int = 0;
const BAD_ARGUMENT: c_int = -1;

/// The text of the last error on this thread ("" if none), owned by the
/// library (the caller must not free it). Valid and unchanged until the
/// next failing call on this thread (successful calls leave it) or the
/// thread's exit.
#[unsafe(no_mangle)]
pub extern "C" fn skytables_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Opens (memory-maps) a table file; NULL on failure (see
/// `skytables_last_error`).
///
/// # Safety
/// `path` is NULL or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_open(path: *const c_char) -> *mut SkyTables {
    if path.is_null() {
        set_error("skytables_open: path is NULL");
        return core::ptr::null_mut();
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    let path = unsafe { CStr::from_ptr(path) };
    let Ok(path) = path.to_str() else {
        set_error("skytables_open: path is not UTF-8");
        return core::ptr::null_mut();
    };
    match MappedSky::open(path) {
        Ok(m) => Box::into_raw(Box::new(SkyTables {
            backing: Backing::Mapped(m),
        })),
        Err(e) => {
            let what = match &e {
                OpenError::Io(_) => "cannot open",
                _ => "cannot read",
            };
            set_error(&std::format!("{what} {path}: {e}"));
            core::ptr::null_mut()
        }
    }
}

/// Opens tables from memory (the bytes are copied; the caller may free
/// them afterwards); NULL on failure.
///
/// # Safety
/// `bytes` is NULL or points to `len` readable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_open_memory(bytes: *const u8, len: usize) -> *mut SkyTables {
    if bytes.is_null() {
        set_error("skytables_open_memory: bytes is NULL");
        return core::ptr::null_mut();
    }
    // SAFETY: the caller guarantees `len` readable bytes at `bytes`.
    let src = unsafe { core::slice::from_raw_parts(bytes, len) };
    let mut words = std::vec![0u32; len.div_ceil(4)];
    bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..len].copy_from_slice(src);
    // SAFETY: the words' heap buffer never moves or changes while the
    // handle lives (the Vec is never touched again), and `sky` is only
    // handed out borrowed from the handle, so the 'static never escapes.
    let view: &'static [u8] = unsafe { core::slice::from_raw_parts(words.as_ptr().cast(), len) };
    let n = match Sky::expanded_len(view) {
        Ok(n) => n,
        Err(e) => {
            set_error(&std::format!("cannot read the tables in memory: {e}"));
            return core::ptr::null_mut();
        }
    };
    let mut expanded = std::vec![0.0f32; n];
    // SAFETY: as for `words`: the buffer never moves, is written only by
    // the loader below, and lives as long as the handle.
    let buffer: &'static mut [f32] =
        unsafe { core::slice::from_raw_parts_mut(expanded.as_mut_ptr(), n) };
    match Sky::from_bytes_expanded(view, buffer) {
        Ok(sky) => Box::into_raw(Box::new(SkyTables {
            backing: Backing::Owned {
                sky,
                _words: words,
                _expanded: expanded,
            },
        })),
        Err(e) => {
            set_error(&std::format!("cannot read the tables in memory: {e}"));
            core::ptr::null_mut()
        }
    }
}

/// Closes a handle (NULL is ignored).
///
/// # Safety
/// `tables` is NULL or a handle from `skytables_open*` not yet closed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_close(tables: *mut SkyTables) {
    if !tables.is_null() {
        // SAFETY: created by Box::into_raw in an open call, closed once.
        drop(unsafe { Box::from_raw(tables) });
    }
}

/// Checks every section's checksum: 0 if all match, else -1 (the section
/// is named by `skytables_last_error`).
///
/// # Safety
/// `tables` is NULL or an open handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_verify(tables: *const SkyTables) -> c_int {
    // SAFETY: per the contract.
    let Some(t) = (unsafe { tables.as_ref() }) else {
        set_error("skytables_verify: tables is NULL");
        return BAD_ARGUMENT;
    };
    match t.sky().verify() {
        Ok(()) => OK,
        Err(u32::MAX) => {
            set_error("the header or directory checksum does not match");
            BAD_ARGUMENT
        }
        Err(i) => {
            set_error(&std::format!("section {i}: checksum mismatch"));
            BAD_ARGUMENT
        }
    }
}

/// Reads a `float[3]` argument.
///
/// # Safety
/// `p` is NULL or points to 3 floats.
unsafe fn read3(p: *const f32) -> Option<Vec3> {
    if p.is_null() {
        return None;
    }
    // SAFETY: 3 readable floats per the contract; read unaligned-safe.
    let a = unsafe { core::ptr::read_unaligned(p.cast::<[f32; 3]>()) };
    Some(Vec3::from_array(a))
}

/// Writes a `float[3]` result.
///
/// # Safety
/// `p` is non-null and points to 3 writable floats.
unsafe fn write3(p: *mut f32, v: Vec3) {
    // SAFETY: per the contract.
    unsafe { core::ptr::write_unaligned(p.cast::<[f32; 3]>(), v.to_array()) }
}

/// Common argument handling: the handle and three input vectors, one
/// output; runs `f` and writes its result.
///
/// # Safety
/// Pointers are NULL or valid as the header documents.
unsafe fn call3(
    name: &str,
    tables: *const SkyTables,
    inputs: [*const f32; 3],
    out: *mut f32,
    f: impl FnOnce(Sky<'_>, Vec3, Vec3, Vec3) -> Vec3,
) -> c_int {
    // SAFETY: per the contract.
    let t = unsafe { tables.as_ref() };
    let (Some(t), false) = (t, out.is_null()) else {
        set_error(&std::format!("{name}: tables or out is NULL"));
        return BAD_ARGUMENT;
    };
    // SAFETY: per the contract.
    let v = unsafe { [read3(inputs[0]), read3(inputs[1]), read3(inputs[2])] };
    let [Some(a), Some(b), Some(c)] = v else {
        set_error(&std::format!("{name}: an input vector is NULL"));
        return BAD_ARGUMENT;
    };
    // SAFETY: checked non-null above; 3 floats per the contract.
    unsafe { write3(out, f(t.sky(), a, b, c)) };
    OK
}

/// Sky radiance (CIE XYZ, W m⁻² sr⁻¹) from `position` along `view`, sun
/// along `to_sun`. Returns 0, or -1 for a NULL argument.
///
/// # Safety
/// `tables` NULL or open; vectors NULL or 3 floats each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_radiance_xyz(
    tables: *const SkyTables,
    position: *const f32,
    view: *const f32,
    to_sun: *const f32,
    out_xyz: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        call3(
            "skytables_radiance_xyz",
            tables,
            [position, view, to_sun],
            out_xyz,
            |s, p, v, l| s.radiance_xyz(p, v, l),
        )
    }
}

/// As `skytables_radiance_xyz`, in linear sRGB.
///
/// # Safety
/// As `skytables_radiance_xyz`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_radiance_srgb(
    tables: *const SkyTables,
    position: *const f32,
    view: *const f32,
    to_sun: *const f32,
    out_rgb: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        call3(
            "skytables_radiance_srgb",
            tables,
            [position, view, to_sun],
            out_rgb,
            |s, p, v, l| s.radiance_srgb(p, v, l),
        )
    }
}

/// Radiance of the sun disk (XYZ, W m⁻² sr⁻¹; 0 outside the disk).
///
/// # Safety
/// As `skytables_radiance_xyz`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_sun_disk_xyz(
    tables: *const SkyTables,
    position: *const f32,
    view: *const f32,
    to_sun: *const f32,
    out_xyz: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        call3(
            "skytables_sun_disk_xyz",
            tables,
            [position, view, to_sun],
            out_xyz,
            |s, p, v, l| s.sun_disk_xyz(p, v, l),
        )
    }
}

/// Solar irradiance at `position` on a surface facing the sun (XYZ,
/// W m⁻²): the sun's colour there.
///
/// # Safety
/// As `skytables_radiance_xyz`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_sun_irradiance(
    tables: *const SkyTables,
    position: *const f32,
    to_sun: *const f32,
    out_xyz: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        call3(
            "skytables_sun_irradiance",
            tables,
            [position, to_sun, to_sun],
            out_xyz,
            |s, p, l, _| s.sun_irradiance_xyz(p, l),
        )
    }
}

/// Transmittance from `position` along `dir` to the ground or the top.
///
/// # Safety
/// As `skytables_radiance_xyz`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_transmittance(
    tables: *const SkyTables,
    position: *const f32,
    dir: *const f32,
    out: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        call3(
            "skytables_transmittance",
            tables,
            [position, dir, dir],
            out,
            |s, p, d, _| s.transmittance(p, d),
        )
    }
}

/// Aerial perspective between `camera` and `target`: in-scattered
/// radiance (XYZ, W m⁻² sr⁻¹) and transmittance.
///
/// # Safety
/// As `skytables_radiance_xyz`; both outputs 3 floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_fog(
    tables: *const SkyTables,
    camera: *const f32,
    target: *const f32,
    to_sun: *const f32,
    out_inscatter_xyz: *mut f32,
    out_transmittance: *mut f32,
) -> c_int {
    if out_transmittance.is_null() {
        set_error("skytables_fog: out_transmittance is NULL");
        return BAD_ARGUMENT;
    }
    let mut t = Vec3::ZERO;
    // SAFETY: forwarded contract; out_transmittance checked above.
    unsafe {
        let status = call3(
            "skytables_fog",
            tables,
            [camera, target, to_sun],
            out_inscatter_xyz,
            |s, c, p, l| {
                let (i, tr) = s.fog_xyz(c, p, l);
                t = tr;
                i
            },
        );
        if status == OK {
            write3(out_transmittance, t);
        }
        status
    }
}

/// Irradiance on a surface at `position` with unit `normal`: from the sky
/// (the voxels) and from the sun (direct, cosine-weighted), XYZ W m⁻².
///
/// # Safety
/// As `skytables_radiance_xyz`; both outputs 3 floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_irradiance(
    tables: *const SkyTables,
    position: *const f32,
    normal: *const f32,
    to_sun: *const f32,
    out_sky_xyz: *mut f32,
    out_sun_xyz: *mut f32,
) -> c_int {
    if out_sun_xyz.is_null() {
        set_error("skytables_irradiance: out_sun_xyz is NULL");
        return BAD_ARGUMENT;
    }
    let mut sun = Vec3::ZERO;
    // SAFETY: forwarded contract; out_sun_xyz checked above.
    unsafe {
        let status = call3(
            "skytables_irradiance",
            tables,
            [position, normal, to_sun],
            out_sky_xyz,
            |s, p, n, l| {
                let (sky, direct) = s.irradiance(p, n, l);
                sun = direct;
                sky
            },
        );
        if status == OK {
            write3(out_sun_xyz, sun);
        }
        status
    }
}

/// Sky radiance for `count` views (`views`: 3·count floats) from one
/// position and sun into `out_xyz` (3·count floats); identical to the
/// single calls.
///
/// # Safety
/// `views` and `out_xyz` NULL or 3·count floats; others as above.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_radiance_xyz_batch(
    tables: *const SkyTables,
    position: *const f32,
    views: *const f32,
    count: usize,
    to_sun: *const f32,
    out_xyz: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        radiance_batch_through(
            "skytables_radiance_xyz_batch",
            false,
            tables,
            (position, to_sun),
            (views, count, out_xyz),
        )
    }
}

/// Elements per stack chunk of the batch calls.
const CHUNK: usize = 64;

/// Runs a Rust batch call over `count` C elements in stack chunks of
/// `CHUNK`: reads each element's `float[3]` input from `input`, calls
/// `batch` on the chunk and hands each result to `write` with its index.
///
/// # Safety
/// `input` is non-null and points to 3·count readable floats; `write` is
/// sound for every index below `count`.
unsafe fn in_chunks<O: Copy>(
    input: *const f32,
    count: usize,
    fill: O,
    mut batch: impl FnMut(&[Vec3], &mut [O]),
    mut write: impl FnMut(usize, O),
) {
    let mut v = [Vec3::ZERO; CHUNK];
    let mut out = [fill; CHUNK];
    for start in (0..count).step_by(CHUNK) {
        let n = CHUNK.min(count - start);
        for (k, v) in v[..n].iter_mut().enumerate() {
            // SAFETY: start + k < count, 3 floats per element per the
            // contract; non-null, so read3 gives Some.
            *v = unsafe { read3(input.add(3 * (start + k))) }.unwrap_or(Vec3::ZERO);
        }
        batch(&v[..n], &mut out[..n]);
        for (k, o) in out[..n].iter().enumerate() {
            write(start + k, *o);
        }
    }
}
/// Batches of at least this many elements go through a per-call
/// `SkyView` / `FogView` (their preparation costs about as much as this
/// many single queries save).
pub const VIEW_BATCH: usize = 256;

/// [`skytables_radiance_xyz_batch`] through a per-call [`crate::SkyLut`]:
/// the sky tables reduced to per-frame grids once (about 36 µs for the
/// default file), then each view four wide in the tables' own encoding.
/// Within 5·10⁻⁵ of the single calls instead of bit-identical, and about
/// 1.7× faster per view than the `SkyView` path: for a frame's pixels in
/// one call.
///
/// # Safety
/// As [`skytables_radiance_xyz_batch`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_radiance_xyz_lut_batch(
    tables: *const SkyTables,
    position: *const f32,
    views: *const f32,
    count: usize,
    to_sun: *const f32,
    out_xyz: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        radiance_batch_through(
            "skytables_radiance_xyz_lut_batch",
            true,
            tables,
            (position, to_sun),
            (views, count, out_xyz),
        )
    }
}

/// The two C radiance batches: through a per-call `SkyLut` (`lut`), or
/// through a `SkyView` from [`VIEW_BATCH`] views and the Rust batch below
/// (the single calls' bits).
///
/// # Safety
/// As [`skytables_radiance_xyz_batch`].
unsafe fn radiance_batch_through(
    name: &str,
    lut: bool,
    tables: *const SkyTables,
    (position, to_sun): (*const f32, *const f32),
    (views, count, out_xyz): (*const f32, usize, *mut f32),
) -> c_int {
    // SAFETY: per the contract.
    let t = unsafe { tables.as_ref() };
    // SAFETY: per the contract.
    let (p, s) = unsafe { (read3(position), read3(to_sun)) };
    let (Some(t), Some(p), Some(s), false, false) = (t, p, s, views.is_null(), out_xyz.is_null())
    else {
        set_error(&std::format!("{name}: a pointer is NULL"));
        return BAD_ARGUMENT;
    };
    let sky = t.sky();
    // SAFETY: i < count, 3 floats per element at `out_xyz`, per the
    // contract.
    let write = |i: usize, o: Vec3| unsafe { write3(out_xyz.add(3 * i), o) };
    if lut {
        let mut buffer = std::vec![0f32; crate::sky_lut_len(&sky)];
        let lut = crate::SkyLut::new(&sky, p, s, &mut buffer);
        let batch = |v: &[Vec3], out: &mut [Vec3]| lut.radiance_xyz_batch(v, out);
        // SAFETY: 3·count floats at `views`, per the contract; `write` as
        // above.
        unsafe { in_chunks(views, count, Vec3::ZERO, batch, write) };
        return OK;
    }
    // Large batches (a frame's pixels) through a SkyView, the camera's
    // stage once (a buffer of sky_view_len floats, about 6 µs); small ones
    // through the Rust batch. Both four views at a time, both the single
    // calls' bits.
    let mut planes = Vec::new();
    if count >= VIEW_BATCH {
        planes.resize(crate::sky_view_len(&sky), 0f32);
    }
    let view = (count >= VIEW_BATCH).then(|| crate::SkyView::new(&sky, p, s, &mut planes));
    let batch = |v: &[Vec3], out: &mut [Vec3]| match &view {
        Some(view) => view.radiance_xyz_batch(v, out),
        None => sky.radiance_xyz_batch(p, v, s, out),
    };
    // SAFETY: as above.
    unsafe { in_chunks(views, count, Vec3::ZERO, batch, write) };
    OK
}

/// Transmittance to the top of the atmosphere from `count` positions
/// (3·count floats) along one direction `dir` (0 where the ray meets the
/// ground): the factor of `skytables_sun_irradiance` for many objects.
/// Outputs 3·count floats; identical to the Rust single calls, four
/// positions at a time.
///
/// # Safety
/// `positions` and `out` NULL or 3·count floats; others as above.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_transmittance_to_top_batch(
    tables: *const SkyTables,
    positions: *const f32,
    count: usize,
    dir: *const f32,
    out: *mut f32,
) -> c_int {
    // SAFETY: per the contract.
    let t = unsafe { tables.as_ref() };
    // SAFETY: per the contract.
    let d = unsafe { read3(dir) };
    let (Some(t), Some(d), false, false) = (t, d, positions.is_null(), out.is_null()) else {
        set_error("skytables_transmittance_to_top_batch: a pointer is NULL");
        return BAD_ARGUMENT;
    };
    let sky = t.sky();
    let batch = |p: &[Vec3], o: &mut [Vec3]| sky.transmittance_to_top_batch(p, d, o);
    // SAFETY: 3·count floats at `positions`; i < count, 3 floats per
    // element at `out`, per the contract.
    unsafe {
        in_chunks(positions, count, Vec3::ZERO, batch, |i, v| {
            write3(out.add(3 * i), v)
        })
    };
    OK
}

/// Aerial perspective for `count` targets (3·count floats) from one camera
/// and sun; outputs 3·count floats each; identical to the single calls.
///
/// # Safety
/// As `skytables_radiance_xyz_batch`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_fog_batch(
    tables: *const SkyTables,
    camera: *const f32,
    targets: *const f32,
    count: usize,
    to_sun: *const f32,
    out_inscatter_xyz: *mut f32,
    out_transmittance: *mut f32,
) -> c_int {
    let io = (targets, count, out_inscatter_xyz, out_transmittance);
    // SAFETY: forwarded contract.
    unsafe { fog_batch_through("skytables_fog_batch", false, tables, camera, to_sun, io) }
}

/// [`skytables_fog_batch`] through a per-call [`crate::FogLut`]: the
/// camera's stage once, then each target four wide. Within 2·10⁻⁴ of the
/// single calls instead of bit-identical, and about 1.7× faster per
/// target than the `FogView` path: for a frame's terrain points in one
/// call.
///
/// # Safety
/// As [`skytables_fog_batch`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_fog_lut_batch(
    tables: *const SkyTables,
    camera: *const f32,
    targets: *const f32,
    count: usize,
    to_sun: *const f32,
    out_inscatter_xyz: *mut f32,
    out_transmittance: *mut f32,
) -> c_int {
    let io = (targets, count, out_inscatter_xyz, out_transmittance);
    // SAFETY: forwarded contract.
    unsafe { fog_batch_through("skytables_fog_lut_batch", true, tables, camera, to_sun, io) }
}

/// The two C fog batches: through a per-call `FogLut` (`lut`), or through
/// a `FogView` from [`VIEW_BATCH`] targets and the Rust batch below (the
/// single calls' bits). `io`: targets, count, in-scatter and transmittance
/// outputs.
///
/// # Safety
/// As [`skytables_fog_batch`].
unsafe fn fog_batch_through(
    name: &str,
    lut: bool,
    tables: *const SkyTables,
    camera: *const f32,
    to_sun: *const f32,
    (targets, count, out_inscatter_xyz, out_transmittance): (*const f32, usize, *mut f32, *mut f32),
) -> c_int {
    // SAFETY: per the contract.
    let t = unsafe { tables.as_ref() };
    // SAFETY: per the contract.
    let (c, s) = unsafe { (read3(camera), read3(to_sun)) };
    let nulls = targets.is_null() || out_inscatter_xyz.is_null() || out_transmittance.is_null();
    let (Some(t), Some(c), Some(s), false) = (t, c, s, nulls) else {
        set_error(&std::format!("{name}: a pointer is NULL"));
        return BAD_ARGUMENT;
    };
    let sky = t.sky();
    let mut planes = Vec::new();
    if lut || count >= VIEW_BATCH {
        planes.resize(crate::fog_view_len(&sky), 0f32);
    }
    let write = |i: usize, (a, b): (Vec3, Vec3)| {
        // SAFETY: i < count, 3 floats per element at both outputs, per
        // the contract.
        unsafe {
            write3(out_inscatter_xyz.add(3 * i), a);
            write3(out_transmittance.add(3 * i), b);
        }
    };
    let fill = (Vec3::ZERO, Vec3::ONE);
    if lut {
        let lut = crate::FogLut::new(&sky, c, s, &mut planes);
        let batch = |p: &[Vec3], out: &mut [(Vec3, Vec3)]| lut.fog_xyz_batch(p, out);
        // SAFETY: 3·count floats at `targets`, per the contract; `write`
        // as above.
        unsafe { in_chunks(targets, count, fill, batch, write) };
        return OK;
    }
    let view = (count >= VIEW_BATCH).then(|| crate::FogView::new(&sky, c, s, &mut planes));
    let batch = |p: &[Vec3], out: &mut [(Vec3, Vec3)]| {
        match &view {
            Some(view) => view.fog_batch(p, out),
            None => sky.fog_batch(c, p, s, out),
        }
        for o in out.iter_mut() {
            o.0 = sky.channels_to_xyz(o.0.to_array());
        }
    };
    // SAFETY: as above.
    unsafe { in_chunks(targets, count, fill, batch, write) };
    OK
}

/// Planet radius and top-of-atmosphere radius, m (0 for a NULL handle).
///
/// # Safety
/// `tables` NULL or open.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_planet_radius_m(tables: *const SkyTables) -> f32 {
    // SAFETY: per the contract.
    unsafe { tables.as_ref() }.map_or(0.0, |t| t.sky().planet_radius_m())
}

/// Top-of-atmosphere radius, m (0 for a NULL handle).
///
/// # Safety
/// `tables` NULL or open.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_top_radius_m(tables: *const SkyTables) -> f32 {
    // SAFETY: per the contract.
    unsafe { tables.as_ref() }.map_or(0.0, |t| t.sky().top_radius_m())
}

/// The file's channel count: 3 for XYZ and linear sRGB files, one per
/// wavelength for a spectral file (0 for a NULL handle). The
/// `*_channels` calls write this many floats.
///
/// # Safety
/// `tables` NULL or open.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_channel_count(tables: *const SkyTables) -> usize {
    // SAFETY: per the contract.
    unsafe { tables.as_ref() }.map_or(0, |t| t.sky().channel_count())
}

/// A spectral file's channel `channel`: its wavelength's centre and its
/// bin's lower and upper edge (nm) into `out_nm`. Returns 0, or -1 for a
/// NULL argument, a colour file or a channel past the count.
///
/// # Safety
/// `tables` NULL or open; `out_nm` NULL or 3 writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_channel_wavelength_nm(
    tables: *const SkyTables,
    channel: usize,
    out_nm: *mut f32,
) -> c_int {
    // SAFETY: per the contract.
    let t = unsafe { tables.as_ref() };
    let (Some(t), false) = (t, out_nm.is_null()) else {
        set_error("skytables_channel_wavelength_nm: tables or out_nm is NULL");
        return BAD_ARGUMENT;
    };
    let Some((centre, lo, hi)) = t.sky().channel_wavelength_nm(channel) else {
        set_error(&std::format!(
            "skytables_channel_wavelength_nm: channel {channel} is not a spectral channel of these tables ({} channels, {:?})",
            t.sky().channel_count(),
            t.sky().channel_layout()
        ));
        return BAD_ARGUMENT;
    };
    // SAFETY: checked non-null; 3 floats per the contract.
    unsafe { write3(out_nm, Vec3::new(centre, lo, hi)) };
    OK
}

/// Common argument handling of the `*_channels` calls: the handle, three
/// input vectors and `count` output floats at each of `outs` (the second
/// may be NULL when the call has one output); runs `f` on them and
/// returns the channels written (0 on a NULL argument, with the error
/// set).
///
/// # Safety
/// Pointers are NULL or valid as the header documents; each non-NULL
/// output holds `count` writable, aligned floats.
unsafe fn call_channels(
    name: &str,
    tables: *const SkyTables,
    inputs: [*const f32; 3],
    outs: [*mut f32; 2],
    count: usize,
    two_outputs: bool,
    f: impl FnOnce(Sky<'_>, [Vec3; 3], &mut [f32], &mut [f32]) -> usize,
) -> usize {
    // SAFETY: per the contract.
    let t = unsafe { tables.as_ref() };
    let (Some(t), false, false) = (t, outs[0].is_null(), two_outputs && outs[1].is_null()) else {
        set_error(&std::format!("{name}: tables or an output is NULL"));
        return 0;
    };
    // SAFETY: per the contract.
    let v = unsafe { [read3(inputs[0]), read3(inputs[1]), read3(inputs[2])] };
    let [Some(a), Some(b), Some(c)] = v else {
        set_error(&std::format!("{name}: an input vector is NULL"));
        return 0;
    };
    // SAFETY: non-null, `count` writable aligned floats per the contract.
    let first = unsafe { core::slice::from_raw_parts_mut(outs[0], count) };
    let second: &mut [f32] = if two_outputs {
        // SAFETY: as `first`; checked non-null above.
        unsafe { core::slice::from_raw_parts_mut(outs[1], count) }
    } else {
        &mut []
    };
    f(t.sky(), [a, b, c], first, second)
}

/// Sky radiance per channel (W m⁻² sr⁻¹ per channel; a spectral file's in
/// W m⁻² sr⁻¹ nm⁻¹ at each channel's wavelength) into `out`, which holds
/// `count` floats. Returns the channels written, min(count,
/// skytables_channel_count), or 0 for a NULL argument.
///
/// # Safety
/// `tables` NULL or open; vectors NULL or 3 floats each; `out` NULL or
/// `count` floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_radiance_channels(
    tables: *const SkyTables,
    position: *const f32,
    view: *const f32,
    to_sun: *const f32,
    out: *mut f32,
    count: usize,
) -> usize {
    // SAFETY: forwarded contract.
    unsafe {
        call_channels(
            "skytables_radiance_channels",
            tables,
            [position, view, to_sun],
            [out, core::ptr::null_mut()],
            count,
            false,
            |s, [p, v, l], o, _| s.radiance_channels(p, v, l, o),
        )
    }
}

/// The sun disk per channel, as `skytables_radiance_channels`.
///
/// # Safety
/// As `skytables_radiance_channels`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_sun_disk_channels(
    tables: *const SkyTables,
    position: *const f32,
    view: *const f32,
    to_sun: *const f32,
    out: *mut f32,
    count: usize,
) -> usize {
    // SAFETY: forwarded contract.
    unsafe {
        call_channels(
            "skytables_sun_disk_channels",
            tables,
            [position, view, to_sun],
            [out, core::ptr::null_mut()],
            count,
            false,
            |s, [p, v, l], o, _| s.sun_disk_channels(p, v, l, o),
        )
    }
}

/// Solar irradiance on a surface facing the sun, per channel (W m⁻² per
/// channel; spectral W m⁻² nm⁻¹), as `skytables_radiance_channels`.
///
/// # Safety
/// As `skytables_radiance_channels`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_sun_irradiance_channels(
    tables: *const SkyTables,
    position: *const f32,
    to_sun: *const f32,
    out: *mut f32,
    count: usize,
) -> usize {
    // SAFETY: forwarded contract.
    unsafe {
        call_channels(
            "skytables_sun_irradiance_channels",
            tables,
            [position, to_sun, to_sun],
            [out, core::ptr::null_mut()],
            count,
            false,
            |s, [p, l, _], o, _| s.sun_irradiance_channels(p, l, o),
        )
    }
}

/// Transmittance along `dir` to the ground or the top, per channel (a
/// spectral file's at each wavelength), as `skytables_radiance_channels`.
///
/// # Safety
/// As `skytables_radiance_channels`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_transmittance_channels(
    tables: *const SkyTables,
    position: *const f32,
    dir: *const f32,
    out: *mut f32,
    count: usize,
) -> usize {
    // SAFETY: forwarded contract.
    unsafe {
        call_channels(
            "skytables_transmittance_channels",
            tables,
            [position, dir, dir],
            [out, core::ptr::null_mut()],
            count,
            false,
            |s, [p, d, _], o, _| s.transmittance_channels(p, d, o),
        )
    }
}

/// Sky irradiance on a surface with unit `normal` per channel (no direct
/// sun), as `skytables_radiance_channels`.
///
/// # Safety
/// As `skytables_radiance_channels`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_sky_irradiance_channels(
    tables: *const SkyTables,
    position: *const f32,
    normal: *const f32,
    to_sun: *const f32,
    out: *mut f32,
    count: usize,
) -> usize {
    // SAFETY: forwarded contract.
    unsafe {
        call_channels(
            "skytables_sky_irradiance_channels",
            tables,
            [position, normal, to_sun],
            [out, core::ptr::null_mut()],
            count,
            false,
            |s, [p, n, l], o, _| s.sky_irradiance_channels(p, n, l, o),
        )
    }
}

/// Aerial perspective per channel: the in-scattered radiance into
/// `out_inscatter` and the transmittance into `out_transmittance`, each
/// `count` floats. Returns the channels written to each, or 0 for a NULL
/// argument.
///
/// # Safety
/// As `skytables_radiance_channels`; both outputs `count` floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_fog_channels(
    tables: *const SkyTables,
    camera: *const f32,
    target: *const f32,
    to_sun: *const f32,
    out_inscatter: *mut f32,
    out_transmittance: *mut f32,
    count: usize,
) -> usize {
    // SAFETY: forwarded contract.
    unsafe {
        call_channels(
            "skytables_fog_channels",
            tables,
            [camera, target, to_sun],
            [out_inscatter, out_transmittance],
            count,
            true,
            |s, [c, t, l], i, tr| s.fog_channels(c, t, l, i, tr),
        )
    }
}

/// One camera's and sun's per-frame lookup tables (opaque to C): a
/// [`crate::SkyLut`] and a [`crate::FogLut`] over buffers the frame owns,
/// reading the tables of the [`SkyTables`] it was made from. Immutable
/// once made: any number of threads may query one frame at once.
pub struct SkyTablesFrame {
    tables: Sky<'static>,
    to_sun: Vec3,
    sky: crate::SkyLut<'static, 'static>,
    fog: crate::FogLut<'static, 'static>,
    /// The LUTs' buffers: never moved or touched while the frame lives.
    _sky_buffer: Vec<f32>,
    _fog_buffer: Vec<f32>,
}

/// Makes the per-frame lookup tables of a camera at `camera` (planet-
/// centred, m) with the sun along `to_sun` (about 60 µs for the default
/// file); NULL (and the last error) if a pointer is NULL. Free it with
/// [`skytables_frame_free`] before closing `tables`.
///
/// # Safety
/// `tables` NULL or a live handle that outlives the frame; `camera` and
/// `to_sun` NULL or 3 floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_frame_new(
    tables: *const SkyTables,
    camera: *const f32,
    to_sun: *const f32,
) -> *mut SkyTablesFrame {
    // SAFETY: per the contract.
    let t = unsafe { tables.as_ref() };
    // SAFETY: per the contract.
    let (c, s) = unsafe { (read3(camera), read3(to_sun)) };
    let (Some(t), Some(c), Some(s)) = (t, c, s) else {
        set_error("skytables_frame_new: a pointer is NULL");
        return core::ptr::null_mut();
    };
    // SAFETY: the caller keeps `tables` open while the frame lives (the
    // contract), so the bytes `sky` reads stay valid; the 'static never
    // escapes the frame.
    let sky: Sky<'static> = unsafe { core::mem::transmute::<Sky<'_>, Sky<'static>>(t.sky()) };
    let mut sky_buffer = std::vec![0f32; crate::sky_lut_len(&sky)];
    let mut fog_buffer = std::vec![0f32; crate::fog_view_len(&sky)];
    // SAFETY: the buffers' heap memory never moves or changes while the
    // frame lives (the Vecs are kept in it and never touched again), and
    // the LUTs that borrow them are only used through the frame.
    let (sky_planes, fog_planes): (&'static mut [f32], &'static mut [f32]) = unsafe {
        (
            core::slice::from_raw_parts_mut(sky_buffer.as_mut_ptr(), sky_buffer.len()),
            core::slice::from_raw_parts_mut(fog_buffer.as_mut_ptr(), fog_buffer.len()),
        )
    };
    Box::into_raw(Box::new(SkyTablesFrame {
        tables: sky,
        to_sun: s,
        sky: crate::SkyLut::new(&sky, c, s, sky_planes),
        fog: crate::FogLut::new(&sky, c, s, fog_planes),
        _sky_buffer: sky_buffer,
        _fog_buffer: fog_buffer,
    }))
}

/// Sky radiance (XYZ) for `count` views (3·count floats) from the frame's
/// camera and sun, through its `SkyLut`: the same answers as
/// [`skytables_radiance_xyz_lut_batch`] from that camera and sun.
///
/// # Safety
/// `frame` NULL or from [`skytables_frame_new`], not freed; `views` and
/// `out_xyz` NULL or 3·count floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_frame_radiance_xyz(
    frame: *const SkyTablesFrame,
    views: *const f32,
    count: usize,
    out_xyz: *mut f32,
) -> c_int {
    let batch = |f: &SkyTablesFrame, v: &[Vec3], out: &mut [Vec3]| f.sky.radiance_xyz_batch(v, out);
    // SAFETY: forwarded contract.
    unsafe {
        frame_batch(
            "skytables_frame_radiance_xyz",
            frame,
            views,
            count,
            out_xyz,
            batch,
        )
    }
}

/// Aerial perspective for `count` targets (3·count floats) from the
/// frame's camera and sun, through its `FogLut`: the same answers as
/// [`skytables_fog_lut_batch`] from that camera and sun.
///
/// # Safety
/// As [`skytables_frame_radiance_xyz`]; both outputs 3·count floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_frame_fog(
    frame: *const SkyTablesFrame,
    targets: *const f32,
    count: usize,
    out_inscatter_xyz: *mut f32,
    out_transmittance: *mut f32,
) -> c_int {
    // SAFETY: per the contract.
    let Some(f) = (unsafe { frame.as_ref() }) else {
        set_error("skytables_frame_fog: frame is NULL");
        return BAD_ARGUMENT;
    };
    if targets.is_null() || out_inscatter_xyz.is_null() || out_transmittance.is_null() {
        set_error("skytables_frame_fog: a pointer is NULL");
        return BAD_ARGUMENT;
    }
    let write = |i: usize, (a, b): (Vec3, Vec3)| {
        // SAFETY: i < count, 3 floats per element at both outputs, per
        // the contract.
        unsafe {
            write3(out_inscatter_xyz.add(3 * i), a);
            write3(out_transmittance.add(3 * i), b);
        }
    };
    let batch = |p: &[Vec3], out: &mut [(Vec3, Vec3)]| f.fog.fog_xyz_batch(p, out);
    // SAFETY: 3·count floats at `targets`, per the contract.
    unsafe { in_chunks(targets, count, (Vec3::ZERO, Vec3::ONE), batch, write) };
    OK
}

/// The sun's colour (XYZ, W m⁻² on a surface facing the sun) at `count`
/// positions (3·count floats) with the frame's sun: identical to
/// [`skytables_sun_irradiance`] at each (the transmittance batch, four
/// positions at a time).
///
/// # Safety
/// As [`skytables_frame_radiance_xyz`], with `positions` for `views`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_frame_sun_irradiance(
    frame: *const SkyTablesFrame,
    positions: *const f32,
    count: usize,
    out_xyz: *mut f32,
) -> c_int {
    let batch = |f: &SkyTablesFrame, p: &[Vec3], out: &mut [Vec3]| {
        f.tables.sun_irradiance_xyz_batch(p, f.to_sun, out)
    };
    // SAFETY: forwarded contract.
    unsafe {
        frame_batch(
            "skytables_frame_sun_irradiance",
            frame,
            positions,
            count,
            out_xyz,
            batch,
        )
    }
}

/// A frame's batch from `count` float[3] inputs to `count` float[3]
/// outputs through `batch`, with the NULL checks.
///
/// # Safety
/// As [`skytables_frame_radiance_xyz`].
unsafe fn frame_batch(
    name: &str,
    frame: *const SkyTablesFrame,
    input: *const f32,
    count: usize,
    out_xyz: *mut f32,
    batch: impl Fn(&SkyTablesFrame, &[Vec3], &mut [Vec3]),
) -> c_int {
    // SAFETY: per the contract.
    let Some(f) = (unsafe { frame.as_ref() }) else {
        set_error(&std::format!("{name}: frame is NULL"));
        return BAD_ARGUMENT;
    };
    if input.is_null() || out_xyz.is_null() {
        set_error(&std::format!("{name}: a pointer is NULL"));
        return BAD_ARGUMENT;
    }
    // SAFETY: i < count, 3 floats per element at `out_xyz`, per the
    // contract.
    let write = |i: usize, o: Vec3| unsafe { write3(out_xyz.add(3 * i), o) };
    // SAFETY: 3·count floats at `input`, per the contract.
    unsafe { in_chunks(input, count, Vec3::ZERO, |v, out| batch(f, v, out), write) };
    OK
}

/// Frees a frame (NULL is ignored).
///
/// # Safety
/// `frame` NULL or from [`skytables_frame_new`], freed once.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn skytables_frame_free(frame: *mut SkyTablesFrame) {
    if !frame.is_null() {
        // SAFETY: created by Box::into_raw in skytables_frame_new, freed
        // once.
        drop(unsafe { Box::from_raw(frame) });
    }
}
