//! Opening a file: every structural check happens here, once.

use core::fmt;
// `sqrt` through `Real` (libm) in no_std builds; with the `std` feature
// std's inherent float methods shadow it and the import goes unused.
#[allow(unused_imports)]
use skytables_formats::Real;
use skytables_formats::layout::{
    self, Axis, AxisMapping, ChannelLayout, ElementType, LayoutError, SectionEntry, SectionKind,
    ValueEncoding,
};
use skytables_formats::mapping;
use skytables_formats::spec::{self, AerialTag, Channels};

/// Constituents whose single scattering the runtime can hold.
pub const MAX_SCATTERERS: usize = 8;

/// Why bytes cannot be opened. Allocation-free; `Display` names the cause.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum LoadError {
    /// The header or directory is invalid (the section's kind, when known).
    Layout {
        /// What the layout check found.
        error: LayoutError,
        /// The kind of the section concerned, if it could be read.
        kind: Option<SectionKind>,
    },
    /// This runtime reads little-endian tables on little-endian hosts only.
    BigEndianHost,
    /// A section's bytes are not 4-byte aligned in memory.
    Misaligned {
        /// Section index.
        section: u32,
    },
    /// A section the runtime needs is absent.
    MissingSection {
        /// Its name.
        kind: &'static str,
    },
    /// A section's shape is not what its kind requires.
    BadShape {
        /// Section index.
        section: u32,
        /// Its name.
        kind: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
    /// A section does not meet its kind's spec (the file contract,
    /// `skytables_formats::spec`): the field, the value and what the spec
    /// wants are in `mismatch`.
    Contract {
        /// Section index.
        section: u32,
        /// Its name.
        kind: &'static str,
        /// What does not match.
        mismatch: skytables_formats::spec::Mismatch,
    },
    /// The file stores f16 tables, or is spectral (its channels are
    /// regrouped three by three at open), and no (or too small an)
    /// expansion buffer was given: see [`Sky::from_bytes_expanded`].
    NeedsExpansion {
        /// The first section that did not fit.
        section: u32,
        /// Its name.
        kind: &'static str,
        /// f32 values the whole file needs ([`Sky::expanded_len`]).
        needed: usize,
        /// f32 values the buffer holds.
        available: usize,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LoadError::Layout { error, kind } => {
                if let (Some(k), Some(i)) = (kind, section_of(&error)) {
                    write!(f, "{} [section {i} is the {}]", error, k.name())
                } else {
                    write!(f, "{error}")
                }
            }
            LoadError::BigEndianHost => {
                f.write_str("this runtime reads skytab files on little-endian hosts only")
            }
            LoadError::Misaligned { section } => write!(
                f,
                "section {section} is not 4-byte aligned in memory: map the file or load it into an aligned buffer"
            ),
            LoadError::MissingSection { kind } => {
                write!(
                    f,
                    "the file has no {kind} section: rebake with this version"
                )
            }
            LoadError::BadShape {
                section,
                kind,
                reason,
            } => write!(f, "section {section} ({kind}): {reason}"),
            LoadError::Contract {
                section,
                kind,
                mismatch,
            } => write!(f, "section {section} ({kind}): {mismatch}"),
            LoadError::NeedsExpansion {
                section,
                kind,
                needed,
                available,
            } => write!(
                f,
                "section {section} ({kind}) stores f16 values or spectral channels: open the file with Sky::from_bytes_expanded and a buffer of {needed} f32 (Sky::expanded_len; this one holds {available}), or with MappedSky::open"
            ),
        }
    }
}

fn section_of(e: &LayoutError) -> Option<u32> {
    match *e {
        LayoutError::BadEntryField { section, .. }
        | LayoutError::BadAxis { section, .. }
        | LayoutError::SectionOutOfRange { section, .. }
        | LayoutError::SectionSizeMismatch { section, .. } => Some(section),
        LayoutError::Overlap { a, .. } => Some(a),
        _ => None,
    }
}

/// A 4-D sky table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Table4<'a> {
    pub data: &'a [f32],
    pub axes: [Axis; 4],
    pub log: bool,
    /// Query-time constants of the axes.
    pub k: AxisConsts,
}

/// A 5-D aerial-perspective table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Table5<'a> {
    pub data: &'a [f32],
    pub axes: [Axis; 5],
    pub log: bool,
    /// Query-time constants of the axes.
    pub k: AxisConsts,
}

/// The sun zenith cosine (cos 84°: the sun 6° above the horizon) below
/// which the single aerial tables' two sun slabs combine by their square
/// roots (`fog.rs` `shadow_value`): every sun interval whose upper node lies
/// below it. There the planet's shadow
/// crosses the tables' chords, and a chord's single scattering falls by
/// half every 0.2° of the sun while the nodes are about 0.9° apart: from
/// 188 m toward a sun 1.1° below over 100 km the linear chord between
/// nodes is +11 %, the geometric one −22 %, the square roots' within
/// 0.5 % (the quadrature, `probe-fog --method single`). Above it (day)
/// the tables are read linearly as before; at a node both agree, so the
/// band's edge has no seam.
pub(crate) const SHADOW_BAND_TOP_SUN_COS: f64 = 0.104_528_463_267_653_47;

/// Constants of a table's sun and radius axes, computed once at open (in
/// f64) so a query only multiplies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AxisConsts {
    /// 1/A of the sun axis (Bruneton 2017: A = a(μ_s,min)).
    pub sun_inv_big_a: f32,
    /// 1/√(r_max² − R²) of the radius axis.
    pub radius_inv_h: f32,
    /// Whether the sun axis is measured from the viewer's horizon
    /// ([`AxisMapping::SunHorizon`](skytables_formats::layout::AxisMapping::SunHorizon)).
    pub sun_horizon: bool,
    /// (Its constants are the [`Sky`]'s, [`SunHorizonConsts`]: only the
    /// single sky tables, which share one sun axis, have this mapping.)
    /// The sun axis' node coordinate of the horizon (μ_s = 0; mapping 4).
    pub sun_horizon_x: f32,
    /// The aerial tables' sun axis' node coordinate of the sun
    /// at [`SHADOW_BAND_TOP_SUN_COS`] (6° above the horizon): sun
    /// intervals below it combine the single tables' two sun slabs by
    /// their square roots (`fog.rs` `shadow_value`); −∞ (no band) when the
    /// single tables are log-encoded.
    pub shadow_band_x: f32,
    /// Nodes added in the top interval of the sun axis
    /// ([`AxisMapping::SunCosineZenith`](skytables_formats::layout::AxisMapping::SunCosineZenith):
    /// [`mapping::ZENITH_SUN_NODES`]; 0 for Bruneton's axis).
    pub sun_zenith_extra: u32,
    /// Bruneton's fraction a where that interval begins
    /// ([`mapping::sun_top_fraction`]).
    pub sun_top_a: f32,
    /// The azimuth axis' constants (a sky table's axis 3).
    pub azimuth: AzimuthConsts,
}

/// The query-time constants of a sky table's azimuth axis (the default:
/// uniform in cos φ).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct AzimuthConsts {
    /// Whether the axis has a core
    /// ([`AxisMapping::AzimuthCore`](skytables_formats::layout::AxisMapping::AzimuthCore)),
    /// not uniform in cos φ.
    pub cored: bool,
    /// The core c, the half angle's sine where the nodes turn from
    /// quadratic to linear in φ (the axis' `lo`).
    pub core: f32,
    /// c².
    pub core_sq: f32,
    /// The coordinate's scale, (n − 1)/(√(1 + c²) − c)
    /// ([`mapping::azimuth_core_scale`]).
    pub scale: f32,
}

impl AzimuthConsts {
    /// The node coordinate of `cos_phi` on the axis of `n` nodes: about
    /// the core, or uniform in cos φ.
    #[inline(always)]
    pub(crate) fn coord(&self, cos_phi: f32, n: u32) -> f32 {
        if self.cored {
            mapping::azimuth_core_coord(cos_phi, self.core, self.core_sq, self.scale)
        } else {
            mapping::cos_phi_coord(cos_phi, n)
        }
    }

    /// For azimuth axis `a` (uniform in cos φ unless its mapping is 14).
    pub(crate) fn of(a: &Axis) -> Self {
        let core = a.lo.clamp(0.0, 1.0);
        match a.mapping {
            AxisMapping::AzimuthCore => AzimuthConsts {
                cored: true,
                core: core as f32,
                core_sq: (core * core) as f32,
                scale: mapping::azimuth_core_scale(a.count, core) as f32,
            },
            _ => NO_AZIMUTH,
        }
    }
}

const NO_AZIMUTH: AzimuthConsts = AzimuthConsts {
    cored: false,
    core: 0.0,
    core_sq: 0.0,
    scale: 0.0,
};

/// The constants for a sun axis from `mu_s_min` and a radius axis up to
/// `r_max`, for a planet of radius `planet` and atmosphere top `top` (m).
pub(crate) fn axis_consts(planet: f64, top: f64, mu_s_min: f64, r_max: f64) -> AxisConsts {
    let h_r = ((r_max - planet) * (r_max + planet)).max(0.0).sqrt();
    AxisConsts {
        sun_inv_big_a: mapping::sun_inverse_span(planet, top, mu_s_min) as f32,
        radius_inv_h: if h_r > 0.0 { (1.0 / h_r) as f32 } else { 0.0 },
        sun_horizon: false,
        sun_horizon_x: 0.0,
        shadow_band_x: 0.0,
        sun_zenith_extra: 0,
        sun_top_a: 0.0,
        azimuth: NO_AZIMUTH,
    }
}

/// The query-time constants of a sun axis measured from the viewer's
/// horizon ([`AxisMapping::SunHorizon`](skytables_formats::layout::AxisMapping::SunHorizon)):
/// the single sky tables', held once in the [`Sky`] (they share one sun
/// axis; kept out of [`AxisConsts`] so every table, and every copy of the
/// `Sky`, stays small).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SunHorizonConsts {
    /// The knot over ρ ([`mapping::HorizonKnots`]).
    pub knots: mapping::HorizonKnots<f32>,
    /// The breakpoints that put the ground's horizon on a node
    /// ([`mapping::HorizonNodes`]).
    pub nodes: mapping::HorizonNodes<f32>,
}

impl SunHorizonConsts {
    /// For a sun axis of `count` nodes from `mu_s_min` (< 0) with a radius
    /// axis up to `r_max` (m), on a planet of radius `planet` under a top
    /// at `top` (m).
    fn new(count: u32, planet: f64, top: f64, mu_s_min: f64, r_max: f64) -> Self {
        SunHorizonConsts {
            knots: mapping::HorizonKnots::new(planet, top, mu_s_min, r_max).to_f32(),
            nodes: mapping::HorizonNodes::new(count, planet, top, mu_s_min).to_f32(),
        }
    }
}

const NO_KNOTS: mapping::HorizonKnots<f32> = mapping::HorizonKnots {
    factors: [[0.0; 2]; mapping::HORIZON_KNOT_SEGMENTS + 1],
    scale: 0.0,
    inv_big_a: 0.0,
};

const NO_KNOT: mapping::HorizonNodes<f32> = mapping::HorizonNodes {
    from: [0.0; 5],
    to: [0.0; 5],
    slope: [0.0; 4],
};

/// Constants of the planet and atmosphere for the mappings (f32, from
/// f64 at open): the coordinate module's [`mapping::Shell`].
pub(crate) type PlanetConsts = mapping::Shell<f32>;

const NO_CONSTS: AxisConsts = AxisConsts {
    sun_inv_big_a: 0.0,
    radius_inv_h: 0.0,
    sun_horizon: false,
    sun_horizon_x: 0.0,
    shadow_band_x: 0.0,
    sun_zenith_extra: 0,
    sun_top_a: 0.0,
    azimuth: NO_AZIMUTH,
};

const NO_HORIZON: SunHorizonConsts = SunHorizonConsts {
    knots: NO_KNOTS,
    nodes: NO_KNOT,
};

/// The directional transmittance voxels and their directions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Voxels<'a> {
    /// [direction][μ_s][r][3].
    pub data: &'a [f32],
    /// [μ_s][direction][x, y, z, Ω].
    pub dirs: &'a [f32],
    /// (direction count, sun axis, radius axis).
    pub m: u32,
    pub sun_axis: Axis,
    pub radius_axis: Axis,
}

/// The sun disk: its size and radiance profile.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SunDisk {
    pub cos_radius: f32,
    pub sin_radius: f32,
    /// W m⁻² sr⁻¹ per channel: coefficient of μ^k in row k.
    pub coefficients: [[f32; 3]; 6],
}

/// A 3-D table (segment optical depth).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Table3<'a> {
    pub data: &'a [f32],
    pub axes: [Axis; 3],
    /// 1/√(r_max² − R²) of the radius axis.
    pub radius_inv_h: f32,
}

/// The segment columns (kind 17: C_k/d per constituent over the segment
/// table's axes) and the column fold (kind 18: per spectral bin, three
/// channel weights and eight extinction coefficients, m⁻¹).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SegmentColumns<'a> {
    pub table: Table3<'a>,
    /// Constituents per node (1 to 8).
    pub constituents: usize,
    pub fold: &'a [f32],
    /// The in-scatter fold (format 1.9; empty in older files): per bin of
    /// `fold` the 3 × 3 kernel a far piece's in-scatter is attenuated by.
    pub inscatter: &'a [f32],
}

/// Constants of the transmittance table's axes (f32, as a query would
/// compute them): H² and H of the atmosphere, r_max² − R² of the radius axis.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TransmittanceConsts {
    /// The shell's constants in f32 from the table's f32 radii (H, H²;
    /// the sun-axis fields are unused).
    pub shell: mapping::Shell<f32>,
    /// 1/√(r_max² − R²) of the table's radius axis, m⁻¹.
    pub inv_h_r: f32,
}

impl TransmittanceConsts {
    fn new(t: &Table2<'_>) -> Self {
        let (planet, top) = (t.axes[1].lo as f32, t.axes[1].hi as f32);
        let r_max = t.axes[0].hi as f32;
        TransmittanceConsts {
            shell: mapping::Shell::of(planet, top),
            inv_h_r: 1.0 / ((r_max - planet) * (r_max + planet)).max(1.0).sqrt(),
        }
    }
}

/// A 2-D table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Table2<'a> {
    pub data: &'a [f32],
    pub axes: [Axis; 2],
}

/// A spectral file's channels (its methods and the queries on channel
/// groups are in `spectral.rs`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Spectral<'a> {
    /// Channels (1 to [`spec::MAX_CHANNELS`]).
    pub channels: u32,
    /// Groups of three channels, ⌈channels / 3⌉.
    pub groups: u32,
    /// Section kind 16: per channel [centre, lower edge, upper edge (nm),
    /// x̄, ȳ, z̄ over the bin (nm)].
    pub fields: &'a [f32],
    /// The sun section's values, grouped: [group][3], W m⁻² nm⁻¹.
    pub sun: &'a [f32],
    /// The sun disk section's values, grouped: [group][7 rows][3].
    pub sun_disk: &'a [f32],
    /// Σ_c f̄_c E_c for f̄ = x̄, ȳ, z̄: a sunlight-weighted fold's
    /// denominators, W m⁻².
    pub sunlight: [f32; 3],
}

/// An opened table file. Borrowed from the bytes; cheap to copy around.
#[derive(Debug, Clone, Copy)]
pub struct Sky<'a> {
    pub(crate) single: [Option<(Table4<'a>, u32, f32)>; MAX_SCATTERERS],
    /// The single tables' sun axis constants where it is measured from
    /// the viewer's horizon.
    pub(crate) single_sun_horizon: SunHorizonConsts,
    /// Whether the sky tables' view axis places its nodes at √ of the
    /// distance fraction
    /// ([`AxisMapping::ViewCosineSplitRoot`](skytables_formats::layout::AxisMapping::ViewCosineSplitRoot);
    /// every sky table of a file has the same view mapping).
    pub(crate) view_root: bool,
    pub(crate) multiple: Table4<'a>,
    pub(crate) transmittance: Table2<'a>,
    pub(crate) irradiance_direct: Table2<'a>,
    pub(crate) irradiance_diffuse: Table2<'a>,
    pub(crate) sun: [f32; 3],
    /// (cos of the angular radius, sin of it, disk radiance polynomial
    /// coefficients [μ^k][channel]).
    pub(crate) sun_disk: SunDisk,
    pub(crate) aerial_single: [Option<(Table5<'a>, u32, f32)>; MAX_SCATTERERS],
    pub(crate) aerial_multiple: Table5<'a>,
    pub(crate) segment_depth: Table3<'a>,
    /// The segment columns and their fold (format 1.3; `None` in older
    /// files and spectral files): long segments' transmittance.
    pub(crate) columns: Option<SegmentColumns<'a>>,
    /// Irradiance harmonics: [μ_s][r][k][3], with the coefficient count.
    pub(crate) irradiance_sh: (Table2<'a>, u32),
    /// 1/A of the harmonics' sun axis (Bruneton 2017).
    pub(crate) irradiance_sh_inv_big_a: f32,
    /// The transmittance lookup's constants.
    pub(crate) transmittance_k: TransmittanceConsts,
    pub(crate) voxels: Voxels<'a>,
    pub(crate) layout: ChannelLayout,
    /// A spectral file's channels (`None` for XYZ and sRGB files): every
    /// colour table then holds its channels in groups of three, and the
    /// tables above are group 0's (see `spectral.rs`).
    pub(crate) spectral: Option<Spectral<'a>>,
    pub(crate) planet_radius_m: f32,
    pub(crate) top_radius_m: f32,
    /// Planet constants for the query-time mappings.
    pub(crate) geo: PlanetConsts,
    pub(crate) description_hash: u64,
    bytes: &'a [u8],
}

/// The structure every entry must have whatever its kind
/// ([`layout::parse_header`], [`layout::parse_entry`], no overlaps): the
/// header.
fn check_structure(bytes: &[u8]) -> Result<layout::Header, LoadError> {
    let header = layout::parse_header(bytes).map_err(|error| layout_error(bytes, error))?;
    let entry = |i: u32| layout::parse_entry(bytes, &header, i);
    for i in 0..header.section_count {
        entry(i).map_err(|error| layout_error(bytes, error))?;
    }
    layout::check_no_overlap(&header, |i| {
        entry(i).unwrap_or(SectionEntry {
            kind: 0,
            element: 0,
            channels_layout: 0,
            channel_count: 1,
            axis_count: 0,
            tag: 0,
            encoding: 0,
            offset: 0,
            length: 0,
            checksum: 0,
            axes: [Axis {
                count: 1,
                mapping: AxisMapping::Index,
                lo: 0.0,
                hi: 0.0,
            }; 5],
        })
    })
    .map_err(|error| layout_error(bytes, error))?;
    Ok(header)
}

/// A layout error with the kind of the section it names, read from the
/// directory when it can be.
fn layout_error(bytes: &[u8], error: LayoutError) -> LoadError {
    let kind = section_of(&error).and_then(|i| {
        let at = layout::HEADER_SIZE + i as usize * layout::ENTRY_SIZE;
        bytes
            .get(at..at + 4)
            .and_then(|b| SectionKind::from_code(u32::from_le_bytes([b[0], b[1], b[2], b[3]])))
    });
    LoadError::Layout { error, kind }
}

/// Section `i`'s values as f32: in place for f32, widened into the next
/// part of `spare` for f16 (`available_len`: the whole buffer's length,
/// for the refusal).
/// The channels a colour section is regrouped into at open: a spectral
/// section of `n` ≠ 3 channels is stored in the expansion buffer as
/// ⌈n/3⌉ groups, each a 3-channel table of the section's shape (channel
/// 3g + c of a node at channel c of group g's node; channels past n are 0),
/// so every query path reads one group as it reads an XYZ table. `None`:
/// read as stored.
fn regrouped_channels(kind: SectionKind, e: &SectionEntry) -> Option<u32> {
    let spectral = ChannelLayout::from_code(e.channels_layout) == Some(ChannelLayout::Spectral);
    (spectral && spec::spec_of(kind).channels == Channels::Colour && e.channel_count != 3)
        .then_some(e.channel_count)
}

/// The f32 values section `e` needs in the expansion buffer: its f16
/// values widened, or its spectral channels regrouped
/// ([`regrouped_channels`]); 0 if it is read in place.
fn expanded_values(kind: SectionKind, e: &SectionEntry) -> usize {
    let element = ElementType::from_code(e.element);
    let stored = match element {
        Some(ElementType::F16) => (e.length / 2) as usize,
        Some(ElementType::F32) => (e.length / 4) as usize,
        _ => return 0,
    };
    match regrouped_channels(kind, e) {
        Some(n) if n > 0 => {
            let nodes = stored / n as usize;
            nodes
                .saturating_mul(3)
                .saturating_mul(n.div_ceil(3) as usize)
        }
        _ if element == Some(ElementType::F16) => stored,
        _ => 0,
    }
}

fn section_values<'a>(
    bytes: &'a [u8],
    e: &SectionEntry,
    i: u32,
    kind: SectionKind,
    spare: &mut &'a mut [f32],
    available_len: usize,
) -> Result<&'a [f32], LoadError> {
    let element = ElementType::from_code(e.element);
    if !matches!(element, Some(ElementType::F32 | ElementType::F16)) {
        return Err(LoadError::BadShape {
            section: i,
            kind: kind.name(),
            reason: "tables must be f32 or f16",
        });
    }
    let n = expanded_values(kind, e);
    if n == 0 {
        return f32s(bytes, e, i);
    }
    if spare.len() < n {
        return Err(LoadError::NeedsExpansion {
            section: i,
            kind: kind.name(),
            needed: Sky::expanded_len(bytes)?,
            available: available_len,
        });
    }
    let (head, tail) = core::mem::take(spare).split_at_mut(n);
    *spare = tail;
    // parse_entry has checked offset + length against the file.
    let raw = bytes
        .get(e.offset as usize..(e.offset + e.length) as usize)
        .unwrap_or(&[]);
    let value = |k: usize| -> f32 {
        if element == Some(ElementType::F16) {
            raw.get(2 * k..2 * k + 2).map_or(0.0, |h| {
                skytables_formats::half::f16_to_f32(u16::from_le_bytes([h[0], h[1]]))
            })
        } else {
            raw.get(4 * k..4 * k + 4)
                .map_or(0.0, |b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        }
    };
    match regrouped_channels(kind, e) {
        Some(channels) => {
            let channels = channels as usize;
            let nodes = head.len() / 3 / channels.div_ceil(3).max(1);
            for (at, v) in head.iter_mut().enumerate() {
                let (group, rest) = (at / (3 * nodes), at % (3 * nodes));
                let (node, c) = (rest / 3, 3 * group + rest % 3);
                *v = if c < channels {
                    value(node * channels + c)
                } else {
                    0.0
                };
            }
        }
        None => {
            for (k, v) in head.iter_mut().enumerate() {
                *v = value(k);
            }
        }
    }
    Ok(head)
}

/// The sections read from a file, before they are tied together.
#[derive(Default)]
struct Found<'a> {
    single: [Option<(Table4<'a>, u32, f32)>; MAX_SCATTERERS],
    n_single: usize,
    multiple: Option<Table4<'a>>,
    transmittance: Option<Table2<'a>>,
    direct: Option<Table2<'a>>,
    diffuse: Option<Table2<'a>>,
    sun: Option<[f32; 3]>,
    sun_disk: Option<SunDisk>,
    phases: Option<&'a [f32]>,
    aerial_single: [Option<(Table5<'a>, u32, f32)>; MAX_SCATTERERS],
    n_aerial: usize,
    aerial_multiple: Option<Table5<'a>>,
    segment_depth: Option<Table3<'a>>,
    segment_columns: Option<(Table3<'a>, u32, u32)>,
    column_fold: Option<(&'a [f32], u32)>,
    inscatter_fold: Option<(&'a [f32], u32)>,
    irradiance_sh: Option<(Table2<'a>, u32)>,
    voxels: Option<(&'a [f32], SectionEntry)>,
    voxel_dirs: Option<(&'a [f32], SectionEntry, u32)>,
    layout_kind: Option<ChannelLayout>,
    /// The colour sections' layout and channel count (every one the same).
    colour: Option<(ChannelLayout, u32)>,
    /// A spectral file's sun and sun-disk values (regrouped) and its
    /// channels section with the channel count it lists.
    sun_values: &'a [f32],
    sun_disk_values: &'a [f32],
    spectral_channels: Option<(&'a [f32], u32, u32)>,
}

impl<'a> Found<'a> {
    /// Keeps section `i` (of `kind`, its entry `e` already checked against
    /// its `spec`, its values `data`) where the queries will read it.
    fn take(
        &mut self,
        i: u32,
        kind: SectionKind,
        spec: &spec::SectionSpec,
        e: &SectionEntry,
        data: &'a [f32],
    ) -> Result<(), LoadError> {
        if spec.channels == Channels::Colour {
            self.same_colour(i, kind, e)?;
        }
        match kind {
            SectionKind::SkySingle | SectionKind::SkyMultiple => {
                self.sky_table(i, kind, e, data)?
            }
            SectionKind::Transmittance => {
                self.transmittance = Some(Table2 {
                    data,
                    axes: [e.axes[0], e.axes[1]],
                });
            }
            SectionKind::IrradianceDirect | SectionKind::IrradianceDiffuse => {
                let t = Table2 {
                    data,
                    axes: [e.axes[0], e.axes[1]],
                };
                if kind == SectionKind::IrradianceDirect {
                    self.direct = Some(t);
                } else {
                    self.diffuse = Some(t);
                }
            }
            SectionKind::AerialPerspective => self.aerial_table(i, kind, e, data)?,
            SectionKind::Voxels => self.voxels = Some((data, *e)),
            SectionKind::VoxelDirections => self.voxel_dirs = Some((data, *e, i)),
            SectionKind::Sun => {
                // The spec's shape: no axes, 3 channels.
                let clean = |x: f32| if x.is_finite() && x > 0.0 { x } else { 0.0 };
                let v = |c: usize| clean(data.get(c).copied().unwrap_or(0.0));
                self.sun = Some([v(0), v(1), v(2)]);
                self.sun_values = data;
            }
            SectionKind::SpectralChannels => {
                self.spectral_channels = Some((data, e.axes[0].count, i));
            }
            SectionKind::SegmentDepth => {
                self.segment_depth = Some(Table3 {
                    data,
                    axes: [e.axes[0], e.axes[1], e.axes[2]],
                    radius_inv_h: 0.0,
                });
            }
            SectionKind::SegmentColumns => {
                let table = Table3 {
                    data,
                    axes: [e.axes[0], e.axes[1], e.axes[2]],
                    radius_inv_h: 0.0,
                };
                self.segment_columns = Some((table, e.channel_count, i));
            }
            SectionKind::ColumnFold => self.column_fold = Some((data, i)),
            SectionKind::InscatterFold => self.inscatter_fold = Some((data, i)),
            SectionKind::IrradianceSh => {
                self.irradiance_sh = Some((
                    Table2 {
                        data,
                        axes: [e.axes[0], e.axes[1]],
                    },
                    e.axes[2].count,
                ));
            }
            SectionKind::SunDisk => {
                self.sun_disk = Some(sun_disk(data, i)?);
                self.sun_disk_values = data;
            }
            SectionKind::Phases => self.phases = Some(data),
            _ => {}
        }
        Ok(())
    }

    /// Every colour section must have the first one's channel layout and
    /// count (the spec allows each).
    fn same_colour(
        &mut self,
        i: u32,
        kind: SectionKind,
        e: &SectionEntry,
    ) -> Result<(), LoadError> {
        let here = (
            ChannelLayout::from_code(e.channels_layout).unwrap_or(ChannelLayout::Xyz),
            e.channel_count,
        );
        expect(
            *self.colour.get_or_insert(here) == here,
            i,
            kind,
            "its channel layout or count differs from the file's other colour sections",
        )
    }

    /// A sky table: the multiple one, or one constituent's single
    /// scattering (at most [`MAX_SCATTERERS`]).
    fn sky_table(
        &mut self,
        i: u32,
        kind: SectionKind,
        e: &SectionEntry,
        data: &'a [f32],
    ) -> Result<(), LoadError> {
        let t = Table4 {
            data,
            axes: [e.axes[0], e.axes[1], e.axes[2], e.axes[3]],
            log: e.encoding == ValueEncoding::Log as u32,
            k: NO_CONSTS,
        };
        self.layout_kind = ChannelLayout::from_code(e.channels_layout);
        if kind == SectionKind::SkyMultiple {
            self.multiple = Some(t);
            return Ok(());
        }
        push_single(&mut self.single, &mut self.n_single, (t, e.tag), i, kind)
    }

    /// An aerial table, by its tag ([`AerialTag`]): the multiple
    /// scattering, a constituent's single scattering, or the format-1.0
    /// optical depth, which this runtime does not read (it takes the
    /// segment table, kind 14).
    fn aerial_table(
        &mut self,
        i: u32,
        kind: SectionKind,
        e: &SectionEntry,
        data: &'a [f32],
    ) -> Result<(), LoadError> {
        let t = Table5 {
            data,
            axes: e.axes,
            log: e.encoding == ValueEncoding::Log as u32,
            k: NO_CONSTS,
        };
        match AerialTag::from_code(e.tag) {
            Some(AerialTag::Multiple) => self.aerial_multiple = Some(t),
            Some(AerialTag::OpticalDepth) | None => {}
            Some(AerialTag::Single(k)) => {
                push_single(&mut self.aerial_single, &mut self.n_aerial, (t, k), i, kind)?;
            }
        }
        Ok(())
    }

    /// Each single-scattering table's phase function (kind, g) from the
    /// phases section, by its constituent tag; unknown kinds and g outside
    /// (−1, 1) read as no scattering and g = 0.
    fn fill_phases(&mut self) -> Result<(), LoadError> {
        let phases = self.phases.ok_or(LoadError::MissingSection {
            kind: "phase functions",
        })?;
        let fill_phase = |tag: u32| -> (u32, f32) {
            let at = tag as usize * 2;
            let (code, g) = match phases.get(at..at + 2) {
                Some(p) => (p[0], p[1]),
                None => (0.0, 0.0),
            };
            let code = spec::PhaseKind::from_field(code).map_or(0, |k| k as u32);
            let g = if g.is_finite() && g > -1.0 && g < 1.0 {
                g
            } else {
                0.0
            };
            (code, g)
        };
        for s in self.aerial_single.iter_mut().flatten() {
            (s.1, s.2) = fill_phase(s.1);
        }
        for s in self.single.iter_mut().flatten() {
            (s.1, s.2) = fill_phase(s.1);
        }
        Ok(())
    }

    /// The voxels with their directions, which must have the voxels'
    /// direction and sun counts.
    fn voxels(&self) -> Result<Voxels<'a>, LoadError> {
        let (vox_data, vox_entry) = self.voxels.ok_or(LoadError::MissingSection {
            kind: "directional transmittance voxels",
        })?;
        let (dir_data, dir_entry, dir_index) =
            self.voxel_dirs.ok_or(LoadError::MissingSection {
                kind: "voxel directions",
            })?;
        if dir_entry.axes[1].count != vox_entry.axes[0].count
            || dir_entry.axes[0].count != vox_entry.axes[1].count
        {
            return Err(LoadError::BadShape {
                section: dir_index,
                kind: "voxel directions",
                reason: "direction and sun counts differ from the voxels'",
            });
        }
        Ok(Voxels {
            data: vox_data,
            dirs: dir_data,
            m: vox_entry.axes[0].count,
            sun_axis: vox_entry.axes[1],
            radius_axis: vox_entry.axes[2],
        })
    }

    /// The planet's and the atmosphere's radii (m), from the multiple sky
    /// table's view axis; every sky table must be on them (the shared
    /// stencils need it), the single-scattering tables alike. Sets the sky
    /// tables' query-time constants; with them, the single tables' sun axis
    /// constants where it is measured from the viewer's horizon.
    fn sky_tables(&mut self) -> Result<(f64, f64, SunHorizonConsts, bool), LoadError> {
        let multiple = self.multiple.as_mut().ok_or(LoadError::MissingSection {
            kind: "sky multiple scattering",
        })?;
        let (planet, top) = (multiple.axes[2].lo, multiple.axes[2].hi);
        if !(planet > 0.0 && top > planet && top < 1e12) {
            return Err(LoadError::BadShape {
                section: 0,
                kind: "sky multiple scattering",
                reason: "planet and top radii are not 0 < R < R_top",
            });
        }
        let consts = |axes: &[Axis]| {
            let k = axis_consts(planet, top, axes[0].lo, axes[1].hi);
            let extra = match axes[0].mapping {
                AxisMapping::SunCosineZenith => mapping::ZENITH_SUN_NODES,
                _ => 0,
            };
            let file = axes[0].count.saturating_sub(extra);
            AxisConsts {
                // Mapping 11 from μ_s,min ≥ 0 is mapping 4 (its definition).
                sun_horizon: axes[0].mapping == AxisMapping::SunHorizon && axes[0].lo < 0.0,
                sun_zenith_extra: extra,
                sun_top_a: mapping::sun_top_fraction(k.sun_inv_big_a as f64, file) as f32,
                azimuth: AzimuthConsts::of(&axes[3]),
                ..k
            }
        };
        if multiple.axes[0].mapping == AxisMapping::SunCosineZenith
            && multiple.axes[0].count < mapping::ZENITH_SUN_NODES + 2
        {
            return Err(LoadError::BadShape {
                section: 0,
                kind: "sky multiple scattering",
                reason: "its sun axis (mapping 13) has fewer than 7 nodes: 5 near the zenith and Bruneton's 2",
            });
        }
        let sky_ok = |a: &[Axis; 4]| {
            a[2].lo == planet && a[2].hi == top && a[1].lo == planet && a[1].hi <= top
        };
        if !sky_ok(&multiple.axes) {
            return Err(LoadError::BadShape {
                section: 0,
                kind: "sky multiple scattering",
                reason: "the radius axis does not start at the planet or ends above the top",
            });
        }
        multiple.k = consts(&multiple.axes);
        // One view coordinate serves every sky table.
        let view_mapping = multiple.axes[2].mapping;
        let mut first_single: Option<[Axis; 4]> = None;
        for s in self.single.iter_mut().flatten() {
            let same = *first_single.get_or_insert(s.0.axes) == s.0.axes;
            if !same || !sky_ok(&s.0.axes) {
                return Err(LoadError::BadShape {
                    section: 0,
                    kind: "sky single scattering",
                    reason: "the single-scattering tables differ in shape or do not span the planet to the top",
                });
            }
            if s.0.axes[2].mapping != view_mapping {
                return Err(LoadError::BadShape {
                    section: 0,
                    kind: "sky single scattering",
                    reason: "the view axis' mapping differs from the multiple-scattering table's (every sky table must have the same)",
                });
            }
            s.0.k = consts(&s.0.axes);
        }
        let horizon = match self.single.iter().flatten().next() {
            Some((t, ..)) if t.k.sun_horizon => {
                let a = &t.axes;
                SunHorizonConsts::new(a[0].count, planet, top, a[0].lo, a[1].hi)
            }
            _ => NO_HORIZON,
        };
        Ok((planet, top, horizon, mapping::is_root_split(view_mapping)))
    }

    /// The aerial tables and the segment table on the planet `planet` and
    /// top `top` (m), the aerial tables all of one shape; sets their
    /// query-time constants.
    fn fog_tables(&mut self, planet: f64, top: f64) -> Result<(), LoadError> {
        let aerial_multiple = self
            .aerial_multiple
            .as_mut()
            .ok_or(LoadError::MissingSection {
                kind: "aerial perspective (multiple scattering)",
            })?;
        let segment_depth = self
            .segment_depth
            .as_mut()
            .ok_or(LoadError::MissingSection {
                kind: "segment optical depth",
            })?;
        let sa = segment_depth.axes;
        if !(sa[0].lo == planet && sa[0].hi <= top && sa[0].hi > planet) {
            return Err(LoadError::BadShape {
                section: 0,
                kind: "segment optical depth",
                reason: "the radius axis does not start at the planet or leaves the atmosphere",
            });
        }
        segment_depth.radius_inv_h = axis_consts(planet, top, 0.0, sa[0].hi).radius_inv_h;
        let aerial_axes = aerial_multiple.axes;
        let aerial_same = self
            .aerial_single
            .iter()
            .flatten()
            .all(|s| s.0.axes == aerial_axes)
            && aerial_axes[1].lo == planet
            && aerial_axes[1].hi <= top;
        if !aerial_same {
            return Err(LoadError::BadShape {
                section: 0,
                kind: "aerial perspective",
                reason: "the aerial tables differ in shape or their radius axis leaves the atmosphere",
            });
        }
        let k = AxisConsts {
            sun_horizon_x: mapping::sun_coord(
                aerial_axes[0].count,
                planet,
                top,
                aerial_axes[0].lo,
                0.0,
            ) as f32,
            shadow_band_x: mapping::sun_coord(
                aerial_axes[0].count,
                planet,
                top,
                aerial_axes[0].lo,
                SHADOW_BAND_TOP_SUN_COS,
            ) as f32,
            ..axis_consts(planet, top, aerial_axes[0].lo, aerial_axes[1].hi)
        };
        // Log-encoded single tables (f16 files) interpolate geometrically
        // already: no shadow band for them.
        let singles_linear = self.aerial_single.iter().flatten().all(|s| !s.0.log);
        let k = AxisConsts {
            azimuth: AzimuthConsts::of(&aerial_axes[3]),
            shadow_band_x: if singles_linear {
                k.shadow_band_x
            } else {
                f32::NEG_INFINITY
            },
            ..k
        };
        aerial_multiple.k = k;
        for s in self.aerial_single.iter_mut().flatten() {
            s.0.k = k;
        }
        if let Some((table, _, i)) = self.segment_columns.as_mut() {
            let ca = table.axes;
            expect(
                ca[0].lo == planet && ca[0].hi <= top && ca[0].hi > planet,
                *i,
                SectionKind::SegmentColumns,
                "the radius axis does not start at the planet or leaves the atmosphere",
            )?;
            table.radius_inv_h = axis_consts(planet, top, 0.0, ca[0].hi).radius_inv_h;
        }
        Ok(())
    }

    /// The segment columns with their fold (format 1.3): both or neither,
    /// never in a spectral file (whose channels are its bins).
    fn columns(&self) -> Result<Option<SegmentColumns<'a>>, LoadError> {
        if let (Some((_, i)), None) = (self.inscatter_fold, self.column_fold) {
            return Err(LoadError::BadShape {
                section: i,
                kind: SectionKind::InscatterFold.name(),
                reason: "an in-scatter fold without a column fold section",
            });
        }
        match (self.segment_columns, self.column_fold) {
            (None, None) => Ok(None),
            (Some((_, _, i)), None) => Err(LoadError::BadShape {
                section: i,
                kind: SectionKind::SegmentColumns.name(),
                reason: "segment columns without a column fold section",
            }),
            (None, Some((_, i))) => Err(LoadError::BadShape {
                section: i,
                kind: SectionKind::ColumnFold.name(),
                reason: "a column fold without a segment columns section",
            }),
            (Some((table, n, i)), Some((fold, _))) => {
                expect(
                    !matches!(self.colour, Some((ChannelLayout::Spectral, _))),
                    i,
                    SectionKind::SegmentColumns,
                    "a spectral file holds no segment columns",
                )?;
                Ok(Some(SegmentColumns {
                    table,
                    constituents: n as usize,
                    fold,
                    inscatter: self.inscatter_fold(fold)?,
                }))
            }
        }
    }

    /// The in-scatter fold's values (format 1.9), on the column fold's
    /// bins (`fold`, checked); empty when the file has none.
    fn inscatter_fold(&self, fold: &[f32]) -> Result<&'a [f32], LoadError> {
        let Some((values, i)) = self.inscatter_fold else {
            return Ok(&[]);
        };
        let bins = |data: &[f32], fields: u32| data.len() / fields as usize;
        expect(
            bins(values, spec::INSCATTER_FOLD_FIELDS) == bins(fold, spec::COLUMN_FOLD_FIELDS),
            i,
            SectionKind::InscatterFold,
            "its spectral bins are not the column fold's",
        )?;
        Ok(values)
    }

    /// Ties the sections together ([`Found::fill_phases`],
    /// [`Found::voxels`], [`Found::sky_tables`], [`Found::fog_tables`]):
    /// every one the queries need is there, on one planet; the [`Sky`].
    fn assemble(mut self, bytes: &'a [u8], header: &layout::Header) -> Result<Sky<'a>, LoadError> {
        self.fill_phases()?;
        let voxels = self.voxels()?;
        let (planet, top, single_sun_horizon, view_root) = self.sky_tables()?;
        self.fog_tables(planet, top)?;
        let missing = |kind: &'static str| LoadError::MissingSection { kind };
        let transmittance = self.transmittance.ok_or(missing("transmittance"))?;
        let mut sky = Sky {
            single: self.single,
            single_sun_horizon,
            view_root,
            multiple: self.multiple.ok_or(missing("sky multiple scattering"))?,
            transmittance_k: TransmittanceConsts::new(&transmittance),
            irradiance_sh_inv_big_a: 0.0,
            transmittance,
            irradiance_direct: self.direct.ok_or(missing("direct irradiance"))?,
            irradiance_diffuse: self.diffuse.ok_or(missing("diffuse irradiance"))?,
            sun: self.sun.ok_or(missing("sun"))?,
            sun_disk: self.sun_disk.ok_or(missing("sun disk"))?,
            aerial_single: self.aerial_single,
            voxels,
            aerial_multiple: self
                .aerial_multiple
                .ok_or(missing("aerial perspective (multiple scattering)"))?,
            segment_depth: self.segment_depth.ok_or(missing("segment optical depth"))?,
            columns: self.columns()?,
            irradiance_sh: self.irradiance_sh.ok_or(missing("irradiance harmonics"))?,
            layout: self.layout_kind.unwrap_or(ChannelLayout::Xyz),
            spectral: None,
            planet_radius_m: planet as f32,
            geo: PlanetConsts::new(planet, top),
            top_radius_m: top as f32,
            description_hash: header.description_hash,
            bytes,
        };
        // The harmonics' sun-axis 1/A, with the query's own a(μ_s).
        let a = sky.sun_a(sky.irradiance_sh.0.axes[0].lo as f32);
        sky.irradiance_sh_inv_big_a = if a > 0.0 { 1.0 / a } else { 0.0 };
        sky.spectral = self.spectral()?;
        Ok(sky)
    }

    /// A spectral file's channels ([`Spectral`]): its channels section must
    /// list as many channels as its colour sections hold. `None` for a
    /// colour file.
    fn spectral(&self) -> Result<Option<Spectral<'a>>, LoadError> {
        let Some((ChannelLayout::Spectral, n)) = self.colour else {
            return Ok(None);
        };
        let (fields, listed, i) = self.spectral_channels.ok_or(LoadError::MissingSection {
            kind: "spectral channels",
        })?;
        expect(
            listed == n,
            i,
            SectionKind::SpectralChannels,
            "it lists a channel count other than the colour sections'",
        )?;
        Ok(Some(Spectral::new(
            n,
            fields,
            self.sun_values,
            self.sun_disk_values,
        )))
    }
}

/// Keeps a constituent's single-scattering table `(table, constituent)`
/// in the next of `slots` (its phase function filled in later); at most
/// [`MAX_SCATTERERS`].
fn push_single<T>(
    slots: &mut [Option<(T, u32, f32)>; MAX_SCATTERERS],
    count: &mut usize,
    (table, constituent): (T, u32),
    i: u32,
    kind: SectionKind,
) -> Result<(), LoadError> {
    expect(
        *count < MAX_SCATTERERS,
        i,
        kind,
        "more than 8 single-scattering tables",
    )?;
    slots[*count] = Some((table, constituent, 0.0));
    *count += 1;
    Ok(())
}

/// The sun disk section's values (its spec's shape: 7 rows, the angular
/// radius then the coefficients of μ⁰…μ⁵, × 3 channels): the radius must be
/// in (0, 0.2) rad, non-finite coefficients read as 0.
pub(crate) fn sun_disk(data: &[f32], i: u32) -> Result<SunDisk, LoadError> {
    // The spec's shape: 7 rows (the angular radius, then
    // the coefficients of μ⁰…μ⁵) × 3 channels.
    let at = |k: usize| data.get(k).copied().unwrap_or(0.0);
    let radius = at(0);
    expect(
        radius > 0.0 && radius < 0.2,
        i,
        SectionKind::SunDisk,
        "the angular radius is not in (0, 0.2) rad",
    )?;
    let mut coefficients = [[0f32; 3]; 6];
    for (k, row) in coefficients.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let x = at(3 + 3 * k + c);
            *v = if x.is_finite() { x } else { 0.0 };
        }
    }
    Ok(SunDisk {
        cos_radius: libm::cosf(radius),
        sin_radius: libm::sinf(radius),
        coefficients,
    })
}

fn f32s<'a>(bytes: &'a [u8], e: &SectionEntry, index: u32) -> Result<&'a [f32], LoadError> {
    // parse_entry has checked offset + length against the file.
    let slice = bytes
        .get(e.offset as usize..(e.offset + e.length) as usize)
        .ok_or(LoadError::Misaligned { section: index })?;
    bytemuck::try_cast_slice(slice).map_err(|_| LoadError::Misaligned { section: index })
}

fn expect(
    ok: bool,
    section: u32,
    kind: SectionKind,
    reason: &'static str,
) -> Result<(), LoadError> {
    if ok {
        Ok(())
    } else {
        Err(LoadError::BadShape {
            section,
            kind: kind.name(),
            reason,
        })
    }
}

impl<'a> Sky<'a> {
    /// Validates the whole structure of `bytes` (magic, version, sizes,
    /// alignment, axes, the sections the queries need) without reading the
    /// tables' contents; checksums are checked by [`Sky::verify`]. After
    /// this, no query can fail or read outside `bytes`.
    ///
    /// Files with f16 tables need an expansion buffer: this refuses them
    /// with [`LoadError::NeedsExpansion`]; use [`Sky::from_bytes_expanded`].
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, LoadError> {
        Self::from_bytes_expanded(bytes, &mut [])
    }

    /// The number of f32 values [`Sky::from_bytes_expanded`] needs to
    /// expand this file's f16 tables and regroup a spectral file's
    /// channels three by three (0 for an all-f32 colour file). Checks the
    /// header and directory only.
    pub fn expanded_len(bytes: &[u8]) -> Result<usize, LoadError> {
        let header =
            layout::parse_header(bytes).map_err(|error| LoadError::Layout { error, kind: None })?;
        let mut n = 0usize;
        for i in 0..header.section_count {
            let e = layout::parse_entry(bytes, &header, i)
                .map_err(|error| LoadError::Layout { error, kind: None })?;
            if let Some(kind) = SectionKind::from_code(e.kind) {
                n = n.saturating_add(expanded_values(kind, &e));
            }
        }
        Ok(n)
    }

    /// [`Sky::from_bytes`] for files that store tables in f16, and for
    /// spectral files: each f16 section is widened once (exactly) into the
    /// next part of `expanded`, and each colour section of a spectral file
    /// with other than 3 channels is stored there as groups of three
    /// channels (so every query reads a group as it reads an XYZ table);
    /// `expanded` must hold at least [`Sky::expanded_len`] values. Other
    /// f32 sections are read in place. No allocation: the caller owns the
    /// buffer.
    pub fn from_bytes_expanded(
        bytes: &'a [u8],
        expanded: &'a mut [f32],
    ) -> Result<Self, LoadError> {
        if cfg!(target_endian = "big") {
            return Err(LoadError::BigEndianHost);
        }
        let header = check_structure(bytes)?;
        let available_len = expanded.len();
        let mut spare: &'a mut [f32] = expanded;
        let mut found = Found::default();
        for i in 0..header.section_count {
            let e = layout::parse_entry(bytes, &header, i)
                .map_err(|error| layout_error(bytes, error))?;
            let Some(kind) = SectionKind::from_code(e.kind) else {
                continue; // newer minor versions may add kinds
            };
            let spec = spec::check(kind, &e).map_err(|mismatch| LoadError::Contract {
                section: i,
                kind: kind.name(),
                mismatch,
            })?;
            if kind == SectionKind::Metadata {
                continue;
            }
            let data = section_values(bytes, &e, i, kind, &mut spare, available_len)?;
            found.take(i, kind, spec, &e, data)?;
        }
        found.assemble(bytes, &header)
    }

    /// Checks the header's and the directory's checksums (format 1.1), then
    /// every section's: `Err(section index)` for the first mismatch,
    /// `Err(u32::MAX)` for the header or the directory.
    pub fn verify(&self) -> Result<(), u32> {
        // parse_header checks the header's and the directory's checksums.
        let Ok(header) = layout::parse_header(self.bytes) else {
            return Err(u32::MAX);
        };
        for i in 0..header.section_count {
            let Ok(e) = layout::parse_entry(self.bytes, &header, i) else {
                return Err(i);
            };
            let data = self
                .bytes
                .get(e.offset as usize..(e.offset + e.length) as usize)
                .unwrap_or(&[]);
            if layout::fnv1a64(data) != e.checksum {
                return Err(i);
            }
        }
        Ok(())
    }

    /// The hash of the bake description in the header (tells bakes apart).
    pub fn description_hash(&self) -> u64 {
        self.description_hash
    }

    /// Planet (ground) radius, m.
    pub fn planet_radius_m(&self) -> f32 {
        self.planet_radius_m
    }

    /// Top-of-atmosphere radius, m.
    pub fn top_radius_m(&self) -> f32 {
        self.top_radius_m
    }
}
