//! Spectral files: any channel count the format allows (1 to
//! [`MAX_CHANNELS`]), answered per channel and folded to colour.
//!
//! At open a spectral file's colour tables are stored as groups of three
//! channels (`load.rs`, `regrouped_channels`): group g holds channels
//! 3g, 3g + 1 and 3g + 2 of every node in the layout of a 3-channel table
//! of the same shape. A query on a spectral file runs the 3-channel query
//! once per group ([`Sky::group`]), so every path a colour file takes
//! (the mappings, the stencils, the log decoding, the ground, space) is
//! the one a spectral file takes, and writes each group's channels into
//! the caller's slice (the `*_channels` calls) or folds them to CIE XYZ
//! with the weights the file stores (section kind 16: x̄, ȳ, z̄ integrated
//! over each channel's wavelength bin, nm). A colour query on a spectral
//! file therefore costs ⌈n/3⌉ times the colour file's; the per-frame
//! paths ([`crate::SkyView`], [`crate::SkyLut`], [`crate::FogView`],
//! [`crate::FogLut`]) answer a spectral file through these calls.
//!
//! Radiance and irradiance fold as X = Σ_c x̄_c L_c (W m⁻² sr⁻¹ from
//! L_c in W m⁻² sr⁻¹ nm⁻¹). Transmittances fold sunlight-weighted, as a
//! colour bake stores them: T_X = Σ_c x̄_c E_c T_c / Σ_c x̄_c E_c, E the
//! sun section's top-of-atmosphere irradiance per channel.

use crate::load::{Sky, Spectral, sun_disk};
use glam::Vec3;
use skytables_formats::spec::{MAX_CHANNELS, SPECTRAL_CHANNEL_FIELDS};

impl<'a> Spectral<'a> {
    pub(crate) fn new(
        channels: u32,
        fields: &'a [f32],
        sun: &'a [f32],
        sun_disk: &'a [f32],
    ) -> Self {
        let mut s = Spectral {
            channels: channels.min(MAX_CHANNELS),
            groups: channels.min(MAX_CHANNELS).div_ceil(3),
            fields,
            sun,
            sun_disk,
            sunlight: [0.0; 3],
        };
        let mut sunlight = [0f32; 3];
        for c in 0..s.channels as usize {
            let e = s.sun_channel(c);
            for (k, total) in sunlight.iter_mut().enumerate() {
                *total += s.weight(c, k) * e;
            }
        }
        s.sunlight = sunlight;
        s
    }

    /// Field `f` of channel `c` (0 if absent or not finite).
    #[inline]
    fn field(&self, c: usize, f: usize) -> f32 {
        let v = self
            .fields
            .get(c * SPECTRAL_CHANNEL_FIELDS as usize + f)
            .copied()
            .unwrap_or(0.0);
        if v.is_finite() { v } else { 0.0 }
    }

    /// x̄ (k = 0), ȳ (1) or z̄ (2) integrated over channel `c`'s bin, nm
    /// (the colour-matching functions are non-negative: a negative stored
    /// weight reads as 0, so colours stay non-negative whatever the file
    /// holds).
    #[inline]
    fn weight(&self, c: usize, k: usize) -> f32 {
        self.field(c, 3 + k).max(0.0)
    }

    /// The sun's top-of-atmosphere irradiance in channel `c`, W m⁻² nm⁻¹.
    #[inline]
    fn sun_channel(&self, c: usize) -> f32 {
        // Group c / 3, place c % 3: float c of the grouped values.
        let e = self.sun.get(c).copied().unwrap_or(0.0);
        if e.is_finite() && e > 0.0 { e } else { 0.0 }
    }

    /// Channel `c`'s wavelength: (centre, lower edge, upper edge), nm.
    fn wavelength_nm(&self, c: usize) -> Option<(f32, f32, f32)> {
        (c < self.channels as usize).then(|| (self.field(c, 0), self.field(c, 1), self.field(c, 2)))
    }
}

/// A group's 3-channel answer as the channels it holds.
type GroupValue = [f32; 3];

impl<'a> Sky<'a> {
    /// The file's channel count: 3 for CIE XYZ and linear sRGB files, one
    /// per wavelength sample or bin for a spectral file (1 to 128). The
    /// `*_channels` calls write this many values.
    pub fn channel_count(&self) -> usize {
        self.spectral.map_or(3, |s| s.channels as usize)
    }

    /// The file's channel layout (XYZ, linear sRGB or spectral).
    pub fn channel_layout(&self) -> skytables_formats::layout::ChannelLayout {
        self.layout
    }

    /// A spectral file's channel `c`: its wavelength sample's centre and
    /// its bin's lower and upper edge, nm. `None` for a colour file or a
    /// channel past [`Sky::channel_count`].
    pub fn channel_wavelength_nm(&self, c: usize) -> Option<(f32, f32, f32)> {
        self.spectral.and_then(|s| s.wavelength_nm(c))
    }

    /// The 3-channel tables of channel group `g` of a spectral file
    /// (channels 3g to 3g + 2; see the module docs): a `Sky` with no
    /// spectral part, whose queries answer those channels.
    pub(crate) fn group(&self, sp: &Spectral<'a>, g: u32) -> Sky<'a> {
        let groups = sp.groups.max(1) as usize;
        let g = g as usize;
        let part = |data: &'a [f32]| -> &'a [f32] {
            let len = data.len() / groups;
            data.get(g * len..(g + 1) * len).unwrap_or(&[])
        };
        let mut s = *self;
        s.spectral = None;
        for (t, _, _) in s.single.iter_mut().flatten() {
            t.data = part(t.data);
        }
        s.multiple.data = part(s.multiple.data);
        s.transmittance.data = part(s.transmittance.data);
        s.irradiance_direct.data = part(s.irradiance_direct.data);
        s.irradiance_diffuse.data = part(s.irradiance_diffuse.data);
        for (t, _, _) in s.aerial_single.iter_mut().flatten() {
            t.data = part(t.data);
        }
        s.aerial_multiple.data = part(s.aerial_multiple.data);
        s.segment_depth.data = part(s.segment_depth.data);
        s.irradiance_sh.0.data = part(s.irradiance_sh.0.data);
        s.voxels.data = part(s.voxels.data);
        let clean = |x: f32| if x.is_finite() && x > 0.0 { x } else { 0.0 };
        let sun = part(sp.sun);
        s.sun = core::array::from_fn(|c| clean(sun.get(c).copied().unwrap_or(0.0)));
        // The disk's radius row was checked at open in group 0; a group
        // whose row differs keeps group 0's disk.
        if let Ok(disk) = sun_disk(part(sp.sun_disk), 0) {
            s.sun_disk = disk;
        }
        s
    }

    /// Runs `f` on every channel group and writes its channels into
    /// `out`; for a colour file `f` on the file itself. Returns the
    /// channels written, min([`Sky::channel_count`], `out.len()`).
    fn each_channel(&self, out: &mut [f32], f: impl Fn(&Sky<'a>) -> GroupValue) -> usize {
        self.each_channel_pair(out, &mut [], |s| (f(s), [0.0; 3]))
    }

    /// [`Sky::each_channel`] for a query with two answers per channel
    /// (the fog's in-scatter and transmittance): the first into `a`, the
    /// second into `b` (as many as fit; `b` may be empty).
    fn each_channel_pair(
        &self,
        a: &mut [f32],
        b: &mut [f32],
        f: impl Fn(&Sky<'a>) -> (GroupValue, GroupValue),
    ) -> usize {
        let n = a.len().min(self.channel_count());
        let groups = match &self.spectral {
            Some(_) => n.div_ceil(3),
            None => 1,
        };
        for g in 0..groups {
            let (va, vb) = match &self.spectral {
                Some(sp) => f(&self.group(sp, g as u32)),
                None => f(self),
            };
            for k in 0..3 {
                let c = 3 * g + k;
                if c >= n {
                    break;
                }
                a[c] = va[k];
                if let Some(o) = b.get_mut(c) {
                    *o = vb[k];
                }
            }
        }
        n
    }

    /// A spectral radiance or irradiance folded to CIE XYZ: Σ_c f̄_c v_c
    /// over every group's channels ([`Sky::group`]), v from `f`.
    pub(crate) fn fold_xyz(
        &self,
        sp: &Spectral<'a>,
        f: impl Fn(&Sky<'a>) -> GroupValue,
    ) -> [f32; 3] {
        self.fold_pair(sp, |s| (f(s), [0.0; 3])).0
    }

    /// A spectral transmittance folded to CIE XYZ sunlight-weighted:
    /// Σ_c f̄_c E_c T_c / Σ_c f̄_c E_c.
    pub(crate) fn fold_sunlit(
        &self,
        sp: &Spectral<'a>,
        f: impl Fn(&Sky<'a>) -> GroupValue,
    ) -> [f32; 3] {
        self.fold_pair(sp, |s| ([0.0; 3], f(s))).1
    }

    /// A query with a radiance and a transmittance per channel (the fog)
    /// folded once per group: ([`Sky::fold_xyz`] of the first,
    /// [`Sky::fold_sunlit`] of the second).
    pub(crate) fn fold_pair(
        &self,
        sp: &Spectral<'a>,
        f: impl Fn(&Sky<'a>) -> (GroupValue, GroupValue),
    ) -> ([f32; 3], [f32; 3]) {
        let n = sp.channels as usize;
        let (mut xyz, mut sunlit) = ([0f32; 3], [0f32; 3]);
        for g in 0..sp.groups {
            let (v, t) = f(&self.group(sp, g));
            for k in 0..3 {
                let c = 3 * g as usize + k;
                if c >= n {
                    break;
                }
                let e = sp.sun_channel(c);
                for j in 0..3 {
                    let w = sp.weight(c, j);
                    xyz[j] += w * v[k];
                    sunlit[j] += w * e * t[k];
                }
            }
        }
        for (o, total) in sunlit.iter_mut().zip(sp.sunlight) {
            *o = if total > 0.0 {
                (*o / total).clamp(0.0, 1.0)
            } else {
                0.0
            };
        }
        let finite = |v: [f32; 3]| v.map(|x| if x.is_finite() { x } else { 0.0 });
        (finite(xyz), finite(sunlit))
    }

    /// [`Sky::radiance`] per channel (W m⁻² sr⁻¹ per channel; for a
    /// spectral file W m⁻² sr⁻¹ nm⁻¹ at each channel's wavelength) into
    /// `out`; returns the channels written (min([`Sky::channel_count`],
    /// `out.len()`)). Allocates nothing.
    pub fn radiance_channels(
        &self,
        position: Vec3,
        view: Vec3,
        to_sun: Vec3,
        out: &mut [f32],
    ) -> usize {
        self.each_channel(out, |s| s.radiance(position, view, to_sun))
    }

    /// [`Sky::sun_disk`] per channel into `out` (as
    /// [`Sky::radiance_channels`]).
    pub fn sun_disk_channels(
        &self,
        position: Vec3,
        view: Vec3,
        to_sun: Vec3,
        out: &mut [f32],
    ) -> usize {
        self.each_channel(out, |s| s.sun_disk(position, view, to_sun))
    }

    /// [`Sky::transmittance`] per channel (for a spectral file at each
    /// channel's wavelength, not sunlight-weighted) into `out`.
    pub fn transmittance_channels(&self, position: Vec3, dir: Vec3, out: &mut [f32]) -> usize {
        self.each_channel(out, |s| s.transmittance(position, dir).to_array())
    }

    /// [`Sky::transmittance_to_top`] per channel into `out`.
    pub fn transmittance_to_top_channels(
        &self,
        position: Vec3,
        dir: Vec3,
        out: &mut [f32],
    ) -> usize {
        self.each_channel(out, |s| s.transmittance_to_top(position, dir).to_array())
    }

    /// [`Sky::sun_irradiance`] per channel (W m⁻² per channel, for a
    /// spectral file W m⁻² nm⁻¹) into `out`.
    pub fn sun_irradiance_channels(&self, position: Vec3, to_sun: Vec3, out: &mut [f32]) -> usize {
        self.each_channel(out, |s| s.sun_irradiance(position, to_sun).to_array())
    }

    /// [`Sky::sky_irradiance`] per channel into `out`.
    pub fn sky_irradiance_channels(
        &self,
        position: Vec3,
        normal: Vec3,
        to_sun: Vec3,
        out: &mut [f32],
    ) -> usize {
        self.each_channel(out, |s| {
            s.sky_irradiance(position, normal, to_sun).to_array()
        })
    }

    /// [`Sky::fog`] per channel: the in-scattered radiance into
    /// `inscatter` and the transmittance into `transmittance`; returns the
    /// channels written to each (the shorter slice bounds both).
    pub fn fog_channels(
        &self,
        camera: Vec3,
        target: Vec3,
        to_sun: Vec3,
        inscatter: &mut [f32],
        transmittance: &mut [f32],
    ) -> usize {
        let n = inscatter.len().min(transmittance.len());
        self.each_channel_pair(&mut inscatter[..n], &mut transmittance[..n], |s| {
            let (i, t) = s.fog(camera, target, to_sun);
            (i.to_array(), t.to_array())
        })
    }
}
