//! The file contract, section by section: for each [`SectionKind`] one
//! declarative [`SectionSpec`] — its axes with their mapping kinds and the
//! counts and ranges they need, what its channels are, how its values are
//! encoded and stored, and what its tag means. The bake builds every
//! section from its spec ([`SectionSpec::axes`]); the runtime's loader
//! checks every directory entry against its spec ([`check`]), and every
//! refusal names the field, the value found and what the spec wants
//! ([`Mismatch`]). `data-schema.md`'s table of section kinds is held to
//! these specs by a test.
//!
//! Physical meaning, units and frames of every kind are in `data-schema.md`
//! ("Section kinds"); this module holds the shape.

use crate::layout::{Axis, AxisMapping, ChannelLayout, ElementType, SectionEntry, SectionKind};
use crate::layout::{MAX_AXES, ValueEncoding};

/// The largest colour channel count a reader of this version must open:
/// XYZ and sRGB have 3, a spectral bake one per wavelength sample or bin.
pub const MAX_CHANNELS: u32 = 128;

/// The fields per channel of the spectral-channels section: the
/// wavelength sample's centre, its bin's lower and upper edge (nm), and
/// x̄, ȳ, z̄ integrated over the bin (nm).
pub const SPECTRAL_CHANNEL_FIELDS: u32 = 6;

/// The most constituents a file holds (the single-scattering tables, the
/// summed shadow table's and the segment columns' channels).
pub const MAX_CONSTITUENTS: u32 = 8;

/// The fields per bin of the column-fold section (format 1.3): the X, Y
/// and Z channels' weights (or the file's three channels'), then the
/// extinction coefficient of constituents 0 to 7 at relative density 1,
/// m⁻¹ (0 past the file's constituents).
pub const COLUMN_FOLD_FIELDS: u32 = 3 + MAX_CONSTITUENTS;

/// The fields per bin of the in-scatter fold (format 1.9): the kernel
/// K_c,j row by row (K_0,0, K_0,1, K_0,2, K_1,0, …), c the channel
/// attenuated and j the channel of the far piece's in-scatter.
pub const INSCATTER_FOLD_FIELDS: u32 = 9;

/// How many nodes an axis may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Count {
    /// At least this many.
    AtLeast(u32),
    /// An even number, at least this many (the split view axis: half the
    /// nodes for rays that hit the ground, half for those that do not).
    EvenAtLeast(u32),
    /// An odd number, at least this many (the shadow table's axes: the
    /// limb is the middle node).
    OddAtLeast(u32),
    /// One of these.
    OneOf(&'static [u32]),
    /// Exactly this many.
    Exactly(u32),
}

impl Count {
    /// Whether `n` nodes satisfy it.
    pub fn allows(self, n: u32) -> bool {
        match self {
            Count::AtLeast(m) => n >= m,
            Count::EvenAtLeast(m) => n >= m && n % 2 == 0,
            Count::OddAtLeast(m) => n >= m && n % 2 == 1,
            Count::OneOf(set) => set.contains(&n),
            Count::Exactly(m) => n == m,
        }
    }

    /// What it wants, for a refusal.
    pub fn describe(self) -> &'static str {
        match self {
            Count::AtLeast(1) => "at least 1 node",
            Count::AtLeast(2) => "at least 2 nodes",
            Count::AtLeast(_) => "more nodes",
            Count::EvenAtLeast(_) => "an even count of at least 4 nodes",
            Count::OddAtLeast(_) => "an odd count of at least 3 nodes",
            Count::OneOf(_) => "9 or 25 nodes",
            Count::Exactly(7) => "exactly 7 nodes",
            Count::Exactly(_) => "a fixed count",
        }
    }
}

/// What an axis's `lo` and `hi` must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite values with `lo < hi` ([`crate::layout::parse_entry`]
    /// checks finiteness).
    Any,
    /// A sun cosine range: −1 ≤ lo < 1, hi = 1.
    SunCosine,
    /// Exactly these.
    Exactly(f64, f64),
    /// lo = 0 and hi > 0 (distances, m).
    FromZero,
    /// The planet radius and the atmosphere's top, lo < hi, both > 0, m.
    Shell,
    /// Not checked (index axes: 0 … n − 1 by convention).
    Unchecked,
}

impl Range {
    /// Whether (lo, hi) satisfy it.
    pub fn allows(self, lo: f64, hi: f64) -> bool {
        match self {
            Range::Any => lo < hi,
            Range::SunCosine => (-1.0..1.0).contains(&lo) && hi == 1.0,
            Range::Exactly(a, b) => lo == a && hi == b,
            Range::FromZero => lo == 0.0 && hi > 0.0,
            Range::Shell => lo > 0.0 && hi > lo,
            Range::Unchecked => true,
        }
    }

    /// What it wants, for a refusal.
    pub fn describe(self) -> &'static str {
        match self {
            Range::Any => "lo < hi",
            Range::SunCosine => "-1 <= lo < 1 and hi = 1",
            Range::Exactly(..) => "the fixed range 0 to 1",
            Range::FromZero => "lo = 0 and hi > 0",
            Range::Shell => "0 < lo < hi (radii, m)",
            Range::Unchecked => "anything",
        }
    }
}

/// One axis of a section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisSpec {
    /// What it is, for refusals and the schema.
    pub name: &'static str,
    /// Its mapping kind (what this code writes).
    pub mapping: AxisMapping,
    /// A mapping kind earlier files used for it, still read (the sky
    /// tables' sun axis before format 1.4: [`AxisMapping::SunCosine`]).
    pub earlier: Option<AxisMapping>,
    /// Its node count.
    pub count: Count,
    /// Its range.
    pub range: Range,
}

/// What a section's channels are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channels {
    /// No channels: bytes (metadata).
    Bytes,
    /// The file's colour channels: CIE XYZ or linear sRGB (3), or spectral
    /// (1 to [`MAX_CHANNELS`], one per bake wavelength).
    Colour,
    /// One per constituent (1 to 8), ln(1 + C/1 m) of column densities.
    PerConstituent,
    /// One field per constituent (1 to 8): the segment columns' mean
    /// densities.
    ConstituentFields,
    /// A fixed number of fields documented per kind.
    Fields(u32),
}

impl Channels {
    /// Whether a section of these channels may have `layout`.
    pub fn allows_layout(self, layout: Option<ChannelLayout>) -> bool {
        match self {
            Channels::Bytes => true,
            Channels::Colour => matches!(
                layout,
                Some(ChannelLayout::Xyz | ChannelLayout::LinearSrgb | ChannelLayout::Spectral)
            ),
            Channels::PerConstituent => layout == Some(ChannelLayout::LogColumnDensity),
            Channels::Fields(_) | Channels::ConstituentFields => {
                layout == Some(ChannelLayout::Fields)
            }
        }
    }

    /// Whether `n` channels in `layout` satisfy these channels' count.
    pub fn allows_count(self, layout: Option<ChannelLayout>, n: u32) -> bool {
        match self {
            Channels::Bytes => true,
            Channels::Colour => match layout {
                Some(ChannelLayout::Spectral) => (1..=MAX_CHANNELS).contains(&n),
                _ => n == 3,
            },
            Channels::PerConstituent | Channels::ConstituentFields => {
                (1..=MAX_CONSTITUENTS).contains(&n)
            }
            Channels::Fields(k) => n == k,
        }
    }
}

impl AxisSpec {
    /// Whether `a` has this axis' mapping, an allowed count and range.
    pub fn allows(&self, a: &Axis) -> bool {
        self.allows_mapping(a.mapping)
            && self.count.allows(a.count)
            && self.range.allows(a.lo, a.hi)
    }

    /// Whether `m` is this axis' mapping or the one earlier files used.
    pub fn allows_mapping(&self, m: AxisMapping) -> bool {
        m == self.mapping || self.earlier == Some(m)
    }
}

/// What a section's values are stored as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// Bytes (metadata).
    Bytes,
    /// f32 or f16 (a grid table).
    Grid,
    /// f32 only (constants: the sun, the phase functions, directions).
    F32,
}

/// How a section's values may be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encodings {
    /// Linear only.
    Linear,
    /// Linear or natural log (the in-scatter tables: log for XYZ and
    /// spectral, linear for sRGB, whose channels can be negative).
    LinearOrLog,
}

/// What a section's tag says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tag {
    /// Always 0.
    Zero,
    /// The constituent whose single scattering it holds (an index into the
    /// phase-function section).
    Constituent,
    /// [`AerialTag`]: a constituent's single scattering, the multiple
    /// scattering or the optical depth.
    Aerial,
}

/// The aerial-perspective section's tags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AerialTag {
    /// Single scattering of constituent `k` (below [`AerialTag::MULTIPLE`]).
    Single(u32),
    /// Multiple scattering.
    Multiple,
    /// The optical depth per metre (format 1.0; 1.1 readers use the
    /// segment optical depth section instead).
    OpticalDepth,
}

impl AerialTag {
    /// The multiple-scattering tag.
    pub const MULTIPLE: u32 = 1000;
    /// The optical-depth tag.
    pub const OPTICAL_DEPTH: u32 = 1001;

    /// From the stored tag (`None`: not an aerial tag).
    pub fn from_code(tag: u32) -> Option<Self> {
        match tag {
            t if t < Self::MULTIPLE => Some(AerialTag::Single(t)),
            Self::MULTIPLE => Some(AerialTag::Multiple),
            Self::OPTICAL_DEPTH => Some(AerialTag::OpticalDepth),
            _ => None,
        }
    }

    /// The stored tag.
    pub fn code(self) -> u32 {
        match self {
            AerialTag::Single(k) => k,
            AerialTag::Multiple => Self::MULTIPLE,
            AerialTag::OpticalDepth => Self::OPTICAL_DEPTH,
        }
    }
}

/// The phase-function kinds of the phase-function section's first field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PhaseKind {
    /// No scattering.
    None = 0,
    /// Rayleigh.
    Rayleigh = 1,
    /// Henyey–Greenstein with asymmetry g.
    HenyeyGreenstein = 2,
    /// Cornette–Shanks with asymmetry g.
    CornetteShanks = 3,
    /// Isotropic.
    Isotropic = 4,
}

impl PhaseKind {
    /// From the stored field (a whole number 0–4 stored as f32; `None`
    /// otherwise).
    pub fn from_field(v: f32) -> Option<Self> {
        Some(match v {
            0.0 => PhaseKind::None,
            1.0 => PhaseKind::Rayleigh,
            2.0 => PhaseKind::HenyeyGreenstein,
            3.0 => PhaseKind::CornetteShanks,
            4.0 => PhaseKind::Isotropic,
            _ => return None,
        })
    }
}

/// One section kind's shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionSpec {
    /// The kind.
    pub kind: SectionKind,
    /// Its axes, slowest first (exactly these many).
    pub axes: &'static [AxisSpec],
    /// Its channels.
    pub channels: Channels,
    /// Its element type.
    pub storage: Storage,
    /// Its value encodings.
    pub encodings: Encodings,
    /// Its tag.
    pub tag: Tag,
    /// Whether a file must have it for the runtime's queries.
    pub required: bool,
}

const fn axis(name: &'static str, mapping: AxisMapping, count: Count, range: Range) -> AxisSpec {
    AxisSpec {
        name,
        mapping,
        earlier: None,
        count,
        range,
    }
}

const SUN: AxisSpec = axis(
    "sun cosine",
    AxisMapping::SunCosine,
    Count::AtLeast(2),
    Range::SunCosine,
);
const RADIUS: AxisSpec = axis(
    "radius",
    AxisMapping::Radius,
    Count::AtLeast(2),
    Range::Shell,
);
const COS_PHI: AxisSpec = axis(
    "cos phi",
    AxisMapping::Linear,
    Count::AtLeast(2),
    Range::Unchecked,
);
const DISTANCE: AxisSpec = axis(
    "distance",
    AxisMapping::DistanceQuadratic,
    Count::AtLeast(2),
    Range::FromZero,
);
/// The single-scattering sky tables' sun axis: from the viewer's horizon
/// since 1.4, the ground's before.
const SKY_SINGLE_SUN: AxisSpec = AxisSpec {
    name: "sun cosine from the viewer's horizon",
    mapping: AxisMapping::SunHorizon,
    earlier: Some(AxisMapping::SunCosine),
    count: Count::AtLeast(2),
    range: Range::SunCosine,
};
/// The sky tables' view axis: √ of the distance fraction within each half
/// since 1.5, the fraction itself before.
const SPLIT_VIEW: AxisSpec = AxisSpec {
    name: "split view cosine",
    mapping: AxisMapping::ViewCosineSplitRoot,
    earlier: Some(AxisMapping::ViewCosineSplit),
    count: Count::EvenAtLeast(4),
    range: Range::Shell,
};
const SKY_SINGLE_AXES: [AxisSpec; 4] = [SKY_SINGLE_SUN, RADIUS, SPLIT_VIEW, COS_PHI];
/// The multiple sky table's sun axis: with nodes added near the zenith
/// since 1.6 (hazy bakes), Bruneton's otherwise.
const SKY_MULTIPLE_SUN: AxisSpec = AxisSpec {
    name: "sun cosine with nodes near the zenith",
    mapping: AxisMapping::SunCosineZenith,
    earlier: Some(AxisMapping::SunCosine),
    count: Count::AtLeast(2),
    range: Range::SunCosine,
};
/// The multiple sky table's azimuth axis: crowded toward the sun's
/// azimuth about a quadratic core since 1.7 (hazy bakes), uniform in
/// cos φ otherwise.
const SKY_MULTIPLE_COS_PHI: AxisSpec = AxisSpec {
    name: "azimuth with a core",
    mapping: AxisMapping::AzimuthCore,
    earlier: Some(AxisMapping::Linear),
    count: Count::AtLeast(2),
    range: Range::Unchecked,
};
const SKY_MULTIPLE_AXES: [AxisSpec; 4] =
    [SKY_MULTIPLE_SUN, RADIUS, SPLIT_VIEW, SKY_MULTIPLE_COS_PHI];
/// The aerial tables' third axis: where the segment ends since 1.8, the
/// view zenith cosine (quadratic about the horizontal) before.
const AERIAL_END: AxisSpec = AxisSpec {
    name: "segment end",
    mapping: AxisMapping::SegmentEnd,
    earlier: Some(AxisMapping::CosineQuadratic),
    count: Count::AtLeast(2),
    range: Range::Unchecked,
};
const FIELD_AXES: [AxisSpec; 2] = [SUN, RADIUS];
const SEGMENT_AXES: [AxisSpec; 3] = [
    RADIUS,
    axis(
        "segment end",
        AxisMapping::Linear,
        Count::AtLeast(2),
        Range::Exactly(0.0, 1.0),
    ),
    DISTANCE,
];

const fn spec(
    kind: SectionKind,
    axes: &'static [AxisSpec],
    channels: Channels,
    storage: Storage,
    encodings: Encodings,
    tag: Tag,
    required: bool,
) -> SectionSpec {
    SectionSpec {
        kind,
        axes,
        channels,
        storage,
        encodings,
        tag,
        required,
    }
}

use Channels::{Colour, Fields};
use Encodings::{Linear, LinearOrLog};
use Storage::{F32, Grid};

/// Every section kind's spec, in kind order (kind k is `SPECS[k − 1]`).
pub const SPECS: [SectionSpec; 19] = [
    spec(
        SectionKind::Metadata,
        &[],
        Channels::Bytes,
        Storage::Bytes,
        Linear,
        Tag::Zero,
        false,
    ),
    spec(
        SectionKind::ShadowTable,
        &[
            axis(
                "shadow radius",
                AxisMapping::ShadowRadius,
                Count::OddAtLeast(3),
                Range::Shell,
            ),
            axis(
                "shadow height",
                AxisMapping::ShadowHeight,
                Count::OddAtLeast(3),
                Range::Shell,
            ),
        ],
        Channels::PerConstituent,
        Grid,
        Linear,
        Tag::Zero,
        false,
    ),
    spec(
        SectionKind::Transmittance,
        &[
            RADIUS,
            axis(
                "transmittance cosine",
                AxisMapping::TransmittanceCosine,
                Count::AtLeast(2),
                Range::Shell,
            ),
        ],
        Colour,
        Grid,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::SkySingle,
        &SKY_SINGLE_AXES,
        Colour,
        Grid,
        LinearOrLog,
        Tag::Constituent,
        true,
    ),
    spec(
        SectionKind::SkyMultiple,
        &SKY_MULTIPLE_AXES,
        Colour,
        Grid,
        LinearOrLog,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::IrradianceDirect,
        &FIELD_AXES,
        Colour,
        Grid,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::IrradianceDiffuse,
        &FIELD_AXES,
        Colour,
        Grid,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::Voxels,
        &[
            axis(
                "direction",
                AxisMapping::Index,
                Count::AtLeast(1),
                Range::Unchecked,
            ),
            SUN,
            RADIUS,
        ],
        Colour,
        Grid,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::VoxelDirections,
        &[
            SUN,
            axis(
                "direction",
                AxisMapping::Index,
                Count::AtLeast(1),
                Range::Unchecked,
            ),
        ],
        Fields(4),
        F32,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(SectionKind::Sun, &[], Colour, F32, Linear, Tag::Zero, true),
    spec(
        SectionKind::Phases,
        &[axis(
            "constituent",
            AxisMapping::Index,
            Count::AtLeast(1),
            Range::Unchecked,
        )],
        Fields(2),
        F32,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::AerialPerspective,
        &[SUN, RADIUS, AERIAL_END, SKY_MULTIPLE_COS_PHI, DISTANCE],
        Colour,
        Grid,
        LinearOrLog,
        Tag::Aerial,
        true,
    ),
    spec(
        SectionKind::SunDisk,
        &[axis(
            "row (angular radius, 6 coefficients)",
            AxisMapping::Index,
            Count::Exactly(7),
            Range::Unchecked,
        )],
        Colour,
        F32,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::SegmentDepth,
        &SEGMENT_AXES,
        Colour,
        Grid,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::IrradianceSh,
        &[
            SUN,
            RADIUS,
            axis(
                "harmonic coefficient",
                AxisMapping::Index,
                Count::OneOf(&[9, 25]),
                Range::Unchecked,
            ),
        ],
        Colour,
        Grid,
        Linear,
        Tag::Zero,
        true,
    ),
    spec(
        SectionKind::SpectralChannels,
        &[axis(
            "channel",
            AxisMapping::Index,
            Count::AtLeast(1),
            Range::Unchecked,
        )],
        Fields(SPECTRAL_CHANNEL_FIELDS),
        F32,
        Linear,
        Tag::Zero,
        false,
    ),
    spec(
        SectionKind::SegmentColumns,
        &SEGMENT_AXES,
        Channels::ConstituentFields,
        Grid,
        Linear,
        Tag::Zero,
        false,
    ),
    spec(
        SectionKind::ColumnFold,
        &[axis(
            "spectral bin",
            AxisMapping::Index,
            Count::AtLeast(1),
            Range::Unchecked,
        )],
        Fields(COLUMN_FOLD_FIELDS),
        F32,
        Linear,
        Tag::Zero,
        false,
    ),
    spec(
        SectionKind::InscatterFold,
        &[axis(
            "spectral bin",
            AxisMapping::Index,
            Count::AtLeast(1),
            Range::Unchecked,
        )],
        Fields(INSCATTER_FOLD_FIELDS),
        F32,
        Linear,
        Tag::Zero,
        false,
    ),
];

/// The spec of `kind`.
pub fn spec_of(kind: SectionKind) -> &'static SectionSpec {
    &SPECS[kind as usize - 1]
}

/// The part of an entry that does not meet its spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// `axis_count`.
    AxisCount,
    /// An axis's mapping code.
    AxisMapping(u32),
    /// An axis's node count.
    AxisNodes(u32),
    /// An axis's `lo`/`hi`.
    AxisRange(u32),
    /// `channel_count`.
    ChannelCount,
    /// `channel_layout`.
    ChannelLayout,
    /// `element_type`.
    ElementType,
    /// `value_encoding`.
    ValueEncoding,
    /// `tag`.
    Tag,
}

/// An entry that does not meet its kind's spec: the field, the value found
/// (as f64: counts and codes are exact) and what the spec wants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mismatch {
    /// The field.
    pub field: Field,
    /// The value found (`lo` for an axis range; `hi` is in `value2`).
    pub value: f64,
    /// The second value of a range (`hi`), else the same as `value`.
    pub value2: f64,
    /// What the spec wants.
    pub expected: &'static str,
    /// The axis's name, for axis fields (else "").
    pub axis: &'static str,
}

impl core::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.field {
            Field::AxisCount => write!(f, "axis_count is {}, {}", self.value, self.expected),
            Field::AxisMapping(i) => write!(
                f,
                "axis {i} ({}) has mapping code {}, {}",
                self.axis, self.value, self.expected
            ),
            Field::AxisNodes(i) => write!(
                f,
                "axis {i} ({}) has {} nodes, the spec wants {}",
                self.axis, self.value, self.expected
            ),
            Field::AxisRange(i) => write!(
                f,
                "axis {i} ({}) runs from {} to {}, the spec wants {}",
                self.axis, self.value, self.value2, self.expected
            ),
            Field::ChannelCount => {
                write!(f, "channel_count is {}, {}", self.value, self.expected)
            }
            Field::ChannelLayout => {
                write!(f, "channel_layout is {}, {}", self.value, self.expected)
            }
            Field::ElementType => write!(f, "element_type is {}, {}", self.value, self.expected),
            Field::ValueEncoding => {
                write!(f, "value_encoding is {}, {}", self.value, self.expected)
            }
            Field::Tag => write!(f, "tag is {}, {}", self.value, self.expected),
        }
    }
}

/// The mapping kinds' expectation texts, by axis mapping (a refusal names
/// the mapping the spec wants).
fn wants_mapping(m: AxisMapping) -> &'static str {
    match m {
        AxisMapping::Linear => "the spec wants 1 (linear)",
        AxisMapping::Radius => "the spec wants 2 (radius)",
        AxisMapping::ViewCosineSplit => "the spec wants 3 (view cosine, horizon split)",
        AxisMapping::SunCosine => "the spec wants 4 (sun cosine)",
        AxisMapping::TransmittanceCosine => "the spec wants 5 (transmittance cosine)",
        AxisMapping::ShadowRadius => "the spec wants 6 (shadow radius)",
        AxisMapping::ShadowHeight => "the spec wants 7 (shadow height)",
        AxisMapping::Index => "the spec wants 8 (index)",
        AxisMapping::DistanceQuadratic => "the spec wants 9 (distance quadratic)",
        AxisMapping::CosineQuadratic => "the spec wants 10 (cosine quadratic)",
        AxisMapping::SunHorizon => {
            "the spec wants 11 (sun cosine from the viewer's horizon) or 4 (sun cosine)"
        }
        AxisMapping::ViewCosineSplitRoot => {
            "the spec wants 12 (view cosine, horizon split, square root) or 3 (view cosine, horizon split)"
        }
        AxisMapping::SunCosineZenith => {
            "the spec wants 13 (sun cosine with nodes near the zenith) or 4 (sun cosine)"
        }
        AxisMapping::AzimuthCore => {
            "the spec wants 14 (azimuth with a core) or 1 (linear in cos phi)"
        }
        AxisMapping::SegmentEnd => "the spec wants 15 (segment end) or 10 (cosine quadratic)",
    }
}

fn mismatch(field: Field, value: f64, expected: &'static str) -> Mismatch {
    Mismatch {
        field,
        value,
        value2: value,
        expected,
        axis: "",
    }
}

/// Checks the shape of a directory entry of kind `kind` against its spec:
/// axis count, each axis's mapping, node count and range, the channels,
/// the element type, the encoding and the tag. (Structural checks every
/// entry passes whatever its kind, such as lengths and overlaps, are
/// [`crate::layout::parse_entry`]'s.)
pub fn check(kind: SectionKind, e: &SectionEntry) -> Result<&'static SectionSpec, Mismatch> {
    let s = spec_of(kind);
    check_axes(s, e)?;
    check_channels(s, e)?;
    check_storage(s, e)?;
    Ok(s)
}

/// The axis count and each axis's mapping, node count and range.
fn check_axes(s: &SectionSpec, e: &SectionEntry) -> Result<(), Mismatch> {
    if e.axis_count as usize != s.axes.len() {
        return Err(mismatch(
            Field::AxisCount,
            e.axis_count as f64,
            match s.axes.len() {
                0 => "the spec wants 0",
                1 => "the spec wants 1",
                2 => "the spec wants 2",
                3 => "the spec wants 3",
                4 => "the spec wants 4",
                _ => "the spec wants 5",
            },
        ));
    }
    for (i, (a, want)) in e.axes.iter().zip(s.axes).take(MAX_AXES).enumerate() {
        let i = i as u32;
        let at = |field, value, value2, expected| Mismatch {
            field,
            value,
            value2,
            expected,
            axis: want.name,
        };
        if !want.allows_mapping(a.mapping) {
            return Err(at(
                Field::AxisMapping(i),
                a.mapping as u32 as f64,
                a.mapping as u32 as f64,
                wants_mapping(want.mapping),
            ));
        }
        if !want.count.allows(a.count) {
            let n = a.count as f64;
            return Err(at(Field::AxisNodes(i), n, n, want.count.describe()));
        }
        if !want.range.allows(a.lo, a.hi) {
            return Err(at(Field::AxisRange(i), a.lo, a.hi, want.range.describe()));
        }
    }
    Ok(())
}

/// The channel layout and count.
fn check_channels(s: &SectionSpec, e: &SectionEntry) -> Result<(), Mismatch> {
    let layout = ChannelLayout::from_code(e.channels_layout);
    let n = e.channel_count;
    let layout_ok = s.channels.allows_layout(layout);
    let count_ok = s.channels.allows_count(layout, n);
    let (layout_wants, count_wants) = match s.channels {
        Channels::Bytes => ("", ""),
        Channels::Colour => (
            "the spec wants 1 (XYZ), 2 (linear sRGB) or 3 (spectral)",
            "the spec wants 3 for XYZ and sRGB, 1 to 128 for spectral",
        ),
        Channels::PerConstituent => (
            "the spec wants 4 (log column density)",
            "the spec wants 1 to 8 (one per constituent)",
        ),
        Channels::ConstituentFields => (
            "the spec wants 5 (fields)",
            "the spec wants 1 to 8 (one per constituent)",
        ),
        Channels::Fields(k) => (
            "the spec wants 5 (fields)",
            match k {
                4 => "the spec wants 4 fields",
                6 => "the spec wants 6 fields",
                11 => "the spec wants 11 fields",
                _ => "the spec wants 2 fields",
            },
        ),
    };
    if !layout_ok {
        return Err(mismatch(
            Field::ChannelLayout,
            e.channels_layout as f64,
            layout_wants,
        ));
    }
    if !count_ok {
        return Err(mismatch(Field::ChannelCount, n as f64, count_wants));
    }
    Ok(())
}

/// The element type, the value encoding and the tag.
fn check_storage(s: &SectionSpec, e: &SectionEntry) -> Result<(), Mismatch> {
    let element = ElementType::from_code(e.element);
    let element_ok = match s.storage {
        Storage::Bytes => element == Some(ElementType::Bytes),
        Storage::Grid => matches!(element, Some(ElementType::F32 | ElementType::F16)),
        Storage::F32 => element == Some(ElementType::F32),
    };
    if !element_ok {
        return Err(mismatch(
            Field::ElementType,
            e.element as f64,
            match s.storage {
                Storage::Bytes => "the spec wants 0 (bytes)",
                Storage::Grid => "the spec wants 1 (f32) or 2 (f16)",
                Storage::F32 => "the spec wants 1 (f32)",
            },
        ));
    }
    let encoding = ValueEncoding::from_code(e.encoding);
    let encoding_ok = match s.encodings {
        Encodings::Linear => encoding == Some(ValueEncoding::Linear),
        Encodings::LinearOrLog => encoding.is_some(),
    };
    if !encoding_ok {
        return Err(mismatch(
            Field::ValueEncoding,
            e.encoding as f64,
            match s.encodings {
                Encodings::Linear => "the spec wants 0 (linear)",
                Encodings::LinearOrLog => "the spec wants 0 (linear) or 1 (log)",
            },
        ));
    }
    let tag_ok = match s.tag {
        Tag::Zero => e.tag == 0,
        Tag::Constituent => e.tag < 8,
        Tag::Aerial => match AerialTag::from_code(e.tag) {
            Some(AerialTag::Single(k)) => k < 8,
            Some(_) => true,
            None => false,
        },
    };
    if !tag_ok {
        return Err(mismatch(
            Field::Tag,
            e.tag as f64,
            match s.tag {
                Tag::Zero => "the spec wants 0",
                Tag::Constituent => "the spec wants a constituent index below 8",
                Tag::Aerial => "the spec wants a constituent index below 8, 1000 or 1001",
            },
        ));
    }
    Ok(())
}

impl SectionSpec {
    /// The axes of a section of this kind with the given node counts and
    /// ranges `(count, lo, hi)`, slowest first: the mapping kinds come
    /// from the spec, so a bake cannot write the wrong one. `None` when
    /// the number of axes, a count or a range does not meet the spec.
    pub fn axes<const N: usize>(&self, shape: [(u32, f64, f64); N]) -> Option<[Axis; N]> {
        if N != self.axes.len() {
            return None;
        }
        let mut out = [Axis {
            count: 1,
            mapping: AxisMapping::Index,
            lo: 0.0,
            hi: 0.0,
        }; N];
        for ((o, &(count, lo, hi)), want) in out.iter_mut().zip(&shape).zip(self.axes) {
            if !want.count.allows(count) || !want.range.allows(lo, hi) {
                return None;
            }
            *o = Axis {
                count,
                mapping: want.mapping,
                lo,
                hi,
            };
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_are_in_kind_order_and_every_kind_has_one() {
        for (i, s) in SPECS.iter().enumerate() {
            assert_eq!(s.kind as usize, i + 1);
            assert_eq!(SectionKind::from_code(i as u32 + 1), Some(s.kind));
            assert!(s.axes.len() <= MAX_AXES);
        }
        assert!(SectionKind::from_code(SPECS.len() as u32 + 1).is_none());
    }

    fn entry(kind: SectionKind) -> SectionEntry {
        let s = spec_of(kind);
        let mut axes = [Axis {
            count: 0,
            mapping: AxisMapping::Index,
            lo: 0.0,
            hi: 0.0,
        }; MAX_AXES];
        for (a, w) in axes.iter_mut().zip(s.axes) {
            let count = match w.count {
                Count::AtLeast(m) => m.max(2),
                Count::EvenAtLeast(m) | Count::OddAtLeast(m) => m,
                Count::OneOf(set) => set[0],
                Count::Exactly(m) => m,
            };
            let (lo, hi) = match w.range {
                Range::Any | Range::Unchecked => (0.0, 1.0),
                Range::SunCosine => (-0.5, 1.0),
                Range::Exactly(a, b) => (a, b),
                Range::FromZero => (0.0, 1e5),
                Range::Shell => (6.36e6, 6.46e6),
            };
            *a = Axis {
                count,
                mapping: w.mapping,
                lo,
                hi,
            };
        }
        let (layout, channels) = match s.channels {
            Channels::Bytes => (ChannelLayout::None, 1),
            Channels::Colour => (ChannelLayout::Xyz, 3),
            Channels::PerConstituent => (ChannelLayout::LogColumnDensity, 3),
            Channels::ConstituentFields => (ChannelLayout::Fields, 3),
            Channels::Fields(k) => (ChannelLayout::Fields, k),
        };
        SectionEntry {
            kind: kind as u32,
            element: match s.storage {
                Storage::Bytes => ElementType::Bytes,
                _ => ElementType::F32,
            } as u16,
            channels_layout: layout as u16,
            channel_count: channels,
            axis_count: s.axes.len() as u32,
            tag: 0,
            encoding: 0,
            offset: 0,
            length: 0,
            checksum: 0,
            axes,
        }
    }

    /// An entry made to each spec passes it; changing any one field the
    /// spec constrains is refused, naming that field and the value.
    #[test]
    fn each_field_the_spec_constrains_is_checked_and_named() {
        for s in &SPECS {
            let good = entry(s.kind);
            assert_eq!(check(s.kind, &good).map(|x| x.kind), Ok(s.kind));
            let mut e = good;
            e.axis_count += 1;
            assert_eq!(check(s.kind, &e).unwrap_err().field, Field::AxisCount);
            for i in 0..s.axes.len() {
                let mut e = good;
                e.axes[i].mapping = if s.axes[i].allows_mapping(AxisMapping::Linear) {
                    AxisMapping::Index
                } else {
                    AxisMapping::Linear
                };
                let m = check(s.kind, &e).unwrap_err();
                assert_eq!(m.field, Field::AxisMapping(i as u32));
                assert_eq!(m.axis, s.axes[i].name);
                let mut e = good;
                e.axes[i].count = 0;
                assert_eq!(
                    check(s.kind, &e).unwrap_err().field,
                    Field::AxisNodes(i as u32)
                );
                if s.axes[i].range != Range::Unchecked {
                    let mut e = good;
                    e.axes[i].hi = e.axes[i].lo - 1.0;
                    let m = check(s.kind, &e).unwrap_err();
                    assert_eq!(m.field, Field::AxisRange(i as u32));
                    assert_eq!((m.value, m.value2), (e.axes[i].lo, e.axes[i].hi));
                }
            }
            if s.channels != Channels::Bytes {
                let mut e = good;
                e.channel_count = 200;
                let m = check(s.kind, &e).unwrap_err();
                assert_eq!((m.field, m.value), (Field::ChannelCount, 200.0));
                let mut e = good;
                e.channels_layout = 0;
                assert_eq!(check(s.kind, &e).unwrap_err().field, Field::ChannelLayout);
            }
            let mut e = good;
            e.element = 9;
            assert_eq!(check(s.kind, &e).unwrap_err().field, Field::ElementType);
            let mut e = good;
            e.encoding = 7;
            assert_eq!(check(s.kind, &e).unwrap_err().field, Field::ValueEncoding);
            let mut e = good;
            e.tag = 5000;
            assert_eq!(check(s.kind, &e).unwrap_err().field, Field::Tag);
        }
    }

    #[test]
    fn colour_sections_open_any_spectral_channel_count_up_to_the_maximum() {
        let mut e = entry(SectionKind::SkyMultiple);
        e.channels_layout = ChannelLayout::Spectral as u16;
        for n in [1, 3, 41, 64, MAX_CHANNELS] {
            e.channel_count = n;
            assert!(check(SectionKind::SkyMultiple, &e).is_ok(), "{n}");
        }
        e.channel_count = MAX_CHANNELS + 1;
        assert!(check(SectionKind::SkyMultiple, &e).is_err());
        // XYZ and sRGB have three.
        e.channels_layout = ChannelLayout::Xyz as u16;
        e.channel_count = 4;
        assert!(check(SectionKind::SkyMultiple, &e).is_err());
    }

    #[test]
    fn axes_take_their_mappings_from_the_spec() {
        let s = spec_of(SectionKind::SegmentDepth);
        let a = s
            .axes([(8, 6.36e6, 6.38e6), (16, 0.0, 1.0), (32, 0.0, 2e5)])
            .unwrap();
        assert_eq!(a[0].mapping, AxisMapping::Radius);
        assert_eq!(a[1].mapping, AxisMapping::Linear);
        assert_eq!(a[2].mapping, AxisMapping::DistanceQuadratic);
        assert!(
            s.axes([(8, 6.36e6, 6.38e6), (16, 0.0, 2.0), (32, 0.0, 2e5)])
                .is_none()
        );
        assert!(s.axes([(8, 6.36e6, 6.38e6), (16, 0.0, 1.0)]).is_none());
        assert!(
            spec_of(SectionKind::SkySingle)
                .axes([
                    (8, -0.2, 1.0),
                    (8, 6.36e6, 6.46e6),
                    (7, 6.36e6, 6.46e6),
                    (8, 1.0, -1.0)
                ])
                .is_none(),
            "the split view axis needs an even count"
        );
    }

    #[test]
    fn aerial_tags_and_phase_kinds_round_trip() {
        for t in [
            AerialTag::Single(0),
            AerialTag::Single(7),
            AerialTag::Multiple,
            AerialTag::OpticalDepth,
        ] {
            assert_eq!(AerialTag::from_code(t.code()), Some(t));
        }
        assert_eq!(AerialTag::from_code(1002), None);
        for k in 0..5u32 {
            assert_eq!(PhaseKind::from_field(k as f32).map(|p| p as u32), Some(k));
        }
        assert_eq!(PhaseKind::from_field(2.5), None);
        assert_eq!(PhaseKind::from_field(f32::NAN), None);
    }
}
