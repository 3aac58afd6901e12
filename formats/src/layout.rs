//! The `*.skytab` file layout, version 1 (see `data-schema.md` for the byte
//! table). Little-endian throughout; parsing reads integers with
//! `from_le_bytes` from checked sub-slices, so it never panics and never
//! reads outside the bytes it is given.
//!
//! A file is: a [`HEADER_SIZE`]-byte header, a directory of
//! `section_count` entries of [`ENTRY_SIZE`] bytes at `directory_offset`,
//! then the sections, each starting at a multiple of [`SECTION_ALIGN`].

use core::fmt;

/// File magic, bytes 0..8.
pub const MAGIC: [u8; 8] = *b"SKYTAB\0\x1a";
/// Written as a little-endian u32 at byte 8; read back as anything else, the
/// file has the wrong endianness (or is not a skytab file).
pub const ENDIAN_MARKER: u32 = 0x0102_0304;
/// Major format version written by this code. A reader refuses newer majors.
pub const FORMAT_MAJOR: u16 = 1;
/// Minor format version written by this code. Minor versions only add.
pub const FORMAT_MINOR: u16 = 9;
/// Size of the fixed header, bytes.
pub const HEADER_SIZE: usize = 128;
/// Size of one section directory entry, bytes.
pub const ENTRY_SIZE: usize = 192;
/// Sections start at multiples of this many bytes.
pub const SECTION_ALIGN: usize = 64;
/// Most sections a file may have.
pub const MAX_SECTIONS: usize = 1024;
/// Most axes a section may have.
pub const MAX_AXES: usize = 5;
/// Most nodes along one axis.
pub const MAX_AXIS_COUNT: u32 = 1 << 16;
/// Header flag bits defined in version 1.0 (none yet). Others are refused.
pub const KNOWN_FLAGS: u64 = 0;

/// What a section holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum SectionKind {
    /// The bake description (canonical atmosphere and scene), UTF-8 JSON.
    Metadata = 1,
    /// Summed shadow table (paper §4.2): per-constituent column density
    /// toward the sun over the sun-aligned cylinder (r_c, z).
    ShadowTable = 2,
    /// Transmittance to the top of the atmosphere over (r, μ).
    Transmittance = 3,
    /// Single scattering of one constituent without its phase function,
    /// over (μ_s, r, μ, cos φ); `tag` is the constituent.
    SkySingle = 4,
    /// Multiple scattering (orders ≥ 2) plus the light the ground reflects,
    /// over (μ_s, r, μ, cos φ).
    SkyMultiple = 5,
    /// Direct solar irradiance on a horizontal surface over (r, μ_s).
    IrradianceDirect = 6,
    /// Sky irradiance on a horizontal surface over (r, μ_s).
    IrradianceDiffuse = 7,
    /// Directional transmittance voxels: converged radiance G arriving along
    /// each sampling direction, over (direction, μ_s, r).
    Voxels = 8,
    /// The sampling directions of [`SectionKind::Voxels`] in the local
    /// frame, with their cells' solid angles, over (direction, μ_s).
    VoxelDirections = 9,
    /// Top-of-atmosphere solar irradiance folded to the channels.
    Sun = 10,
    /// Phase functions: per constituent [kind code, g].
    Phases = 11,
    /// Aerial perspective: in-scatter and transmittance from a camera
    /// altitude over (camera r, distance, view μ, μ_s, cos φ).
    AerialPerspective = 12,
    /// The sun disk (format 1.1): row 0 the angular radius (rad) in every
    /// channel, rows 1–6 the top-of-atmosphere disk radiance polynomial
    /// Σ_k c_k μ^k (W m⁻² sr⁻¹ per channel; μ the cosine on the sun's
    /// surface, 1 at the disk centre, 0 at the limb).
    SunDisk = 13,
    /// Optical depth of straight segments (format 1.1) over (camera r, end
    /// of the segment, distance): −ln(T_c)/d per channel, T_c the
    /// sunlight-weighted transmittance (at d = 0 the local extinction).
    /// The end axis is stored as linear u in [0, 1] (so 1.0 readers, which
    /// check every axis, accept the file and skip the kind); its meaning,
    /// the end altitude h_lo + (h_hi − h_lo)u², is this kind's
    /// (`mapping::segment_end_bounds`).
    SegmentDepth = 14,
    /// Irradiance on a surface of any orientation (format 1.1): real
    /// spherical-harmonic coefficients of the normal (index k = l(l+1)+m,
    /// degree ≤ 4, local frame x toward the sun's azimuth, z up), over
    /// (μ_s, r, k), W m⁻² per channel; from the voxel field's lines (sky
    /// and ground light, all orders, without the direct sun).
    IrradianceSh = 15,
    /// The channels of a spectral file (format 1.2), over (channel): per
    /// channel its wavelength sample's centre and bin edges (nm) and the
    /// CIE 1931 colour-matching functions x̄, ȳ, z̄ integrated over its bin
    /// (nm), so that X = Σ_c x̄_c L_c (likewise Y, Z) folds the channels to
    /// colour. Required in spectral files, absent in colour files.
    SpectralChannels = 16,
    /// Column densities of straight segments (format 1.3), over the
    /// segment optical depth's axes (camera r, end of the segment,
    /// distance): per constituent k, C_k/d = (1/d)∫ρ_k ds (dimensionless
    /// relative density, so C_k/d is the segment's mean density; at d = 0
    /// the local density). Columns add along a segment, where channel
    /// transmittances do not multiply; the runtime folds them to each
    /// channel with [`SectionKind::ColumnFold`]. Colour files only.
    SegmentColumns = 17,
    /// How column densities fold to channel transmittances (format 1.3),
    /// over (spectral bin): per bin the channels' weights w_c (the
    /// sunlight-weighted fold, each channel's weights summing to 1) and
    /// each constituent's extinction coefficient at relative density 1,
    /// m⁻¹: T_c = Σ_bins w_c exp(−Σ_k σ_k C_k). Colour files only.
    ColumnFold = 18,
    /// How the near air's column densities attenuate a far piece's
    /// in-scatter (format 1.9), over (spectral bin, as
    /// [`SectionKind::ColumnFold`]): per bin the 3 × 3 kernel K_c,j of a
    /// three-term reconstruction of the far piece's spectrum from its
    /// channels, so that the attenuated channel c of in-scatter S is
    /// Σ_j (Σ_bins K_c,j exp(−Σ_k σ_k C_k)) S_j (data-schema.md, kind 19).
    /// Colour files with a column fold only.
    InscatterFold = 19,
}

impl SectionKind {
    /// From the code stored in the file.
    pub fn from_code(code: u32) -> Option<Self> {
        use SectionKind::*;
        Some(match code {
            1 => Metadata,
            2 => ShadowTable,
            3 => Transmittance,
            4 => SkySingle,
            5 => SkyMultiple,
            6 => IrradianceDirect,
            7 => IrradianceDiffuse,
            8 => Voxels,
            9 => VoxelDirections,
            10 => Sun,
            11 => Phases,
            12 => AerialPerspective,
            13 => SunDisk,
            14 => SegmentDepth,
            15 => IrradianceSh,
            16 => SpectralChannels,
            17 => SegmentColumns,
            18 => ColumnFold,
            19 => InscatterFold,
            _ => return None,
        })
    }

    /// A human name.
    pub fn name(self) -> &'static str {
        use SectionKind::*;
        match self {
            Metadata => "metadata",
            ShadowTable => "summed shadow table",
            Transmittance => "transmittance",
            SkySingle => "sky single scattering",
            SkyMultiple => "sky multiple scattering",
            IrradianceDirect => "direct irradiance",
            IrradianceDiffuse => "diffuse irradiance",
            Voxels => "directional transmittance voxels",
            VoxelDirections => "voxel directions",
            Sun => "sun",
            Phases => "phase functions",
            AerialPerspective => "aerial perspective",
            SunDisk => "sun disk",
            SegmentDepth => "segment optical depth",
            IrradianceSh => "irradiance harmonics",
            SpectralChannels => "spectral channels",
            SegmentColumns => "segment columns",
            ColumnFold => "column fold",
            InscatterFold => "in-scatter fold",
        }
    }
}

/// Element type of a section's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum ElementType {
    /// Raw bytes (metadata).
    Bytes = 0,
    /// IEEE-754 binary32, little-endian.
    F32 = 1,
    /// IEEE-754 binary16, little-endian.
    F16 = 2,
}

impl ElementType {
    /// From the stored code.
    pub fn from_code(code: u16) -> Option<Self> {
        match code {
            0 => Some(ElementType::Bytes),
            1 => Some(ElementType::F32),
            2 => Some(ElementType::F16),
            _ => None,
        }
    }
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            ElementType::Bytes => 1,
            ElementType::F32 => 4,
            ElementType::F16 => 2,
        }
    }
}

/// What the innermost (channel) dimension of a section means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum ChannelLayout {
    /// Not channels (metadata bytes).
    None = 0,
    /// CIE 1931 XYZ.
    Xyz = 1,
    /// Linear sRGB (Rec. 709 primaries, D65).
    LinearSrgb = 2,
    /// One channel per bake wavelength (listed in the metadata).
    Spectral = 3,
    /// One channel per constituent: ln(1 + C / 1 m) of the column density C.
    LogColumnDensity = 4,
    /// Fixed fields documented per section kind (directions, phases).
    Fields = 5,
}

impl ChannelLayout {
    /// From the stored code.
    pub fn from_code(code: u16) -> Option<Self> {
        use ChannelLayout::*;
        Some(match code {
            0 => None,
            1 => Xyz,
            2 => LinearSrgb,
            3 => Spectral,
            4 => LogColumnDensity,
            5 => Fields,
            _ => return Option::None,
        })
    }
    /// A human name.
    pub fn name(self) -> &'static str {
        use ChannelLayout::*;
        match self {
            None => "none",
            Xyz => "CIE XYZ",
            LinearSrgb => "linear sRGB",
            Spectral => "spectral",
            LogColumnDensity => "ln(1 + column density / m) per constituent",
            Fields => "fields",
        }
    }
}

/// How stored values encode the quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ValueEncoding {
    /// The value itself.
    Linear = 0,
    /// The natural logarithm of the value (floored at [`LOG_FLOOR`] before
    /// taking the log): decode with exp after interpolating, so tables whose
    /// values fall off exponentially (twilight, altitude) interpolate
    /// geometrically.
    Log = 1,
}

/// Smallest value a log-encoded section represents (W m⁻² sr⁻¹ for
/// radiance); smaller values were stored as its log.
pub const LOG_FLOOR: f64 = 1e-12;

impl ValueEncoding {
    /// From the stored code.
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            0 => Some(ValueEncoding::Linear),
            1 => Some(ValueEncoding::Log),
            _ => None,
        }
    }
}

/// How an axis's node index maps to a physical coordinate (each mapping and
/// its inverse are in [`crate::mapping`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum AxisMapping {
    /// Uniform in the value between `lo` and `hi`.
    Linear = 1,
    /// Radius r: uniform in ρ = √(r² − R²) (R = `lo`, top = `hi`).
    Radius = 2,
    /// View zenith cosine with the horizon split: the first half of the
    /// nodes are rays that hit the ground, the second half rays that do not
    /// (Bruneton 2017); `lo`/`hi` are the planet and top radii.
    ViewCosineSplit = 3,
    /// Sun zenith cosine from `lo` (μ_s,min) to `hi` = 1, Bruneton 2017's
    /// mapping through the distance to the top toward the sun: dense near
    /// the horizon (`mapping::sun_coord`).
    SunCosine = 4,
    /// Zenith cosine for transmittance: uniform in the distance to the top
    /// between its minimum and maximum (`lo`/`hi` = planet/top radii).
    TransmittanceCosine = 5,
    /// Shadow-table cylinder radius r_c, quadratic about the planet radius
    /// (`lo` = planet radius, `hi` = top radius).
    ShadowRadius = 6,
    /// Shadow-table position along the sun axis, quadratic in altitude
    /// from the chord's lowest point (`lo` = planet radius, `hi` = top).
    ShadowHeight = 7,
    /// A discrete index (directions, constituents, wavelengths).
    Index = 8,
    /// Distance along a ray, quadratic: d = hi · u² (`lo` = 0).
    DistanceQuadratic = 9,
    /// A cosine crowded toward 0 (the horizontal): μ = sign(u)·u², u uniform
    /// on [−1, 1] (`lo` = −1, `hi` = 1).
    CosineQuadratic = 10,
    /// Sun zenith cosine from `lo` (μ_s,min) to `hi` = 1 measured from the
    /// viewer's horizon (format 1.4): at radius r, Bruneton's coordinate u
    /// of [`SunCosine`](AxisMapping::SunCosine) (over n − 1) is carried
    /// linearly on each side of the knot, a sun on the viewer's horizon
    /// (μ_h = −√(r² − R²)/r, [`crate::mapping::horizon_knot`]), onto the
    /// ground's scale, where the knot is the ground's horizon
    /// ([`crate::mapping::HorizonKnots`]: the knot tabulated over ρ, linear
    /// between its 33 samples up to the radius axis' top); then the
    /// ground's horizon is moved onto a node with denser nodes about it
    /// ([`crate::mapping::HorizonNodes`]). Every radius's own shadow edge
    /// falls on the same node. An axis from μ_s,min ≥ 0 is
    /// [`SunCosine`](AxisMapping::SunCosine).
    SunHorizon = 11,
    /// View zenith cosine with the horizon split, as
    /// [`ViewCosineSplit`](AxisMapping::ViewCosineSplit), but within each
    /// half the node position is √x of its distance fraction x (format
    /// 1.5; [`crate::mapping::split_position`]): the nodes fall about
    /// evenly in angle near the zenith and the nadir as well as near the
    /// horizon, where x alone left the 47° about the zenith of a ground
    /// viewer, or the nadir to 10° below the horizontal of one at 1 km, in
    /// one interval of 24 nodes.
    ViewCosineSplitRoot = 12,
    /// Sun zenith cosine from `lo` (μ_s,min) to `hi` = 1 (format 1.6):
    /// [`SunCosine`](AxisMapping::SunCosine)'s axis of n −
    /// [`crate::mapping::ZENITH_SUN_NODES`] nodes with that many more
    /// inside its top interval, uniform in √a of Bruneton's fraction a
    /// there (about uniform in the sun's zenith angle;
    /// [`crate::mapping::sun_zenith_coord_from_fraction`]). For the light
    /// scattered more than once in haze, whose forward peak turns with the
    /// sun.
    SunCosineZenith = 13,
    /// The view azimuth φ from the sun's (format 1.7), node 0 toward the
    /// sun's azimuth, the last opposite it: uniform in w = √(sin²(φ/2) +
    /// c²) from `lo` = c (the core, 0 ≤ c ≤ 1) to `hi` = √(1 + c²)
    /// ([`crate::mapping::azimuth_core_coord`]). Within about 2c of the
    /// sun's azimuth (in radians) the coordinate is quadratic in φ, as the
    /// sky is there (so the first interval's interpolation is exact for a
    /// sky a − bφ², as on an axis uniform in cos φ); beyond it is linear
    /// in sin(φ/2), so the nodes crowd toward the sun's azimuth (8 nodes,
    /// c = sin 5°: 23° apart there, 59° opposite; uniform in cos φ: 44°
    /// and 44°). For the light scattered more than once in haze, which
    /// keeps the forward peak about the sun's azimuth.
    AzimuthCore = 14,
    /// Where a straight segment from the camera ends (format 1.8), on the
    /// aerial tables' third axis: for a camera at altitude h and a
    /// segment of length d (the table's other axes), the end altitude
    /// h_end from the lowest one the camera sees at that distance (the
    /// ground, or beyond the horizon the tangent's) to h + d (straight
    /// up), quadratic from the lowest: h_end = h_lo + (h_hi − h_lo) u², u
    /// uniform on [0, 1] ([`crate::mapping::segment_end_coord`], the
    /// segment optical-depth table's end axis). `lo` = 0, `hi` = 1.
    /// Terrain targets lie near u = 0 whatever their distance, where a
    /// view-cosine axis put a long downward segment between a node ray
    /// still in the air and one already under the ground.
    SegmentEnd = 15,
}

impl AxisMapping {
    /// From the stored code.
    pub fn from_code(code: u32) -> Option<Self> {
        use AxisMapping::*;
        Some(match code {
            1 => Linear,
            2 => Radius,
            3 => ViewCosineSplit,
            4 => SunCosine,
            5 => TransmittanceCosine,
            6 => ShadowRadius,
            7 => ShadowHeight,
            8 => Index,
            9 => DistanceQuadratic,
            10 => CosineQuadratic,
            11 => SunHorizon,
            12 => ViewCosineSplitRoot,
            13 => SunCosineZenith,
            14 => AzimuthCore,
            15 => SegmentEnd,
            _ => return None,
        })
    }
    /// A human name.
    pub fn name(self) -> &'static str {
        use AxisMapping::*;
        match self {
            Linear => "linear",
            Radius => "radius (uniform in sqrt(r^2 - R^2))",
            ViewCosineSplit => "view cosine, horizon split",
            SunCosine => "sun cosine (Bruneton's, dense near the horizon)",
            TransmittanceCosine => "transmittance cosine (uniform in distance to top)",
            ShadowRadius => "shadow cylinder radius",
            ShadowHeight => "shadow height along the sun axis",
            Index => "index",
            DistanceQuadratic => "distance (quadratic)",
            CosineQuadratic => "cosine, quadratic about the horizontal",
            SunHorizon => "sun cosine from the viewer's horizon (dense about it)",
            SunCosineZenith => "sun cosine (Bruneton's, with nodes added near the zenith)",
            SegmentEnd => {
                "segment end (quadratic from the lowest visible end altitude to straight up)"
            }
            AzimuthCore => {
                "azimuth, uniform in the root of the half angle's sine squared plus the core's"
            }
            ViewCosineSplitRoot => {
                "view cosine, horizon split, square root of the distance fraction"
            }
        }
    }
}

/// One axis of a section: node count, mapping, range parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Number of nodes (≥ 1).
    pub count: u32,
    /// Mapping from node index to coordinate.
    pub mapping: AxisMapping,
    /// First range parameter (meaning per mapping).
    pub lo: f64,
    /// Second range parameter (meaning per mapping).
    pub hi: f64,
}

/// The decoded fixed header.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Major version.
    pub major: u16,
    /// Minor version.
    pub minor: u16,
    /// Number of sections.
    pub section_count: u32,
    /// Byte offset of the directory.
    pub directory_offset: u64,
    /// Total file size the writer recorded, bytes.
    pub file_size: u64,
    /// Flag bits.
    pub flags: u64,
    /// Version of the bake tool, ASCII, zero-padded.
    pub bake_tool_version: [u8; 16],
    /// FNV-1a 64 hash of the canonical bake description (the metadata JSON).
    pub description_hash: u64,
}

/// One decoded directory entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionEntry {
    /// Kind code (see [`SectionKind`]).
    pub kind: u32,
    /// Element type code.
    pub element: u16,
    /// Channel layout code.
    pub channels_layout: u16,
    /// Channels per node (innermost dimension).
    pub channel_count: u32,
    /// Number of axes used (≤ [`MAX_AXES`]).
    pub axis_count: u32,
    /// Kind-specific tag (constituent index for single scattering).
    pub tag: u32,
    /// Value encoding code (see [`ValueEncoding`]).
    pub encoding: u32,
    /// Byte offset of the data.
    pub offset: u64,
    /// Byte length of the data.
    pub length: u64,
    /// FNV-1a 64 of the data bytes.
    pub checksum: u64,
    /// Axes, slowest first; entries past `axis_count` are unused.
    pub axes: [Axis; MAX_AXES],
}

/// Why bytes are not a valid skytab structure. Allocation-free; the runtime
/// wraps it with the section's name.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum LayoutError {
    /// Fewer bytes than the header.
    TooShort {
        /// Bytes available.
        len: usize,
    },
    /// Bytes 0..8 are not the magic.
    BadMagic,
    /// The endianness marker reads as this value.
    WrongEndianness {
        /// The value read.
        marker: u32,
    },
    /// A newer major version than this reader.
    NewerMajor {
        /// File's major.
        major: u16,
        /// File's minor.
        minor: u16,
    },
    /// A header field has an impossible value.
    BadHeaderField {
        /// Field name.
        field: &'static str,
        /// Value read.
        value: u64,
    },
    /// The file is shorter or longer than its header's `file_size`.
    FileSize {
        /// Bytes the header promises.
        promised: u64,
        /// Bytes the file has.
        len: usize,
    },
    /// The header's checksum (format 1.1) does not match its bytes: the
    /// header is damaged.
    DamagedHeader,
    /// The directory's checksum (format 1.1, in the header) does not match
    /// the directory's bytes: the directory is damaged.
    DamagedDirectory,
    /// Unknown flag bits are set.
    UnknownFlags {
        /// The unknown bits.
        bits: u64,
    },
    /// The directory does not fit in the file.
    DirectoryOutOfRange {
        /// Directory end, bytes.
        end: u64,
        /// File length.
        len: usize,
    },
    /// A directory entry field is invalid.
    BadEntryField {
        /// Section index.
        section: u32,
        /// Field name.
        field: &'static str,
        /// Value read.
        value: u64,
    },
    /// A section's axis is invalid.
    BadAxis {
        /// Section index.
        section: u32,
        /// Axis index.
        axis: u32,
        /// What is wrong.
        reason: &'static str,
    },
    /// A section's data runs past the end of the file.
    SectionOutOfRange {
        /// Section index.
        section: u32,
        /// End of the section's data.
        end: u64,
        /// File length.
        len: usize,
    },
    /// A section's length does not match its axes × channels × element size.
    SectionSizeMismatch {
        /// Section index.
        section: u32,
        /// Bytes the axes imply.
        expected: u64,
        /// Bytes the entry records.
        length: u64,
    },
    /// Two sections overlap (or one overlaps the header or directory).
    Overlap {
        /// First section index.
        a: u32,
        /// Second section index (u32::MAX for the header/directory).
        b: u32,
    },
}

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use LayoutError::*;
        match *self {
            TooShort { len } => write!(
                f,
                "the file has {len} bytes, fewer than the {HEADER_SIZE}-byte header"
            ),
            BadMagic => write!(f, "bytes 0..8 are not the skytab magic: not a skytab file"),
            WrongEndianness { marker } => write!(
                f,
                "the endianness marker at byte 8 reads {marker:#010x}, not {ENDIAN_MARKER:#010x}: \
                 wrong endianness or not a skytab file"
            ),
            NewerMajor { major, minor } => write!(
                f,
                "format {major}.{minor} is newer than this reader ({FORMAT_MAJOR}.x): rebake or update"
            ),
            BadHeaderField { field, value } => {
                write!(f, "header field {field} has the invalid value {value}")
            }
            FileSize { promised, len } => {
                if (len as u64) < promised {
                    write!(
                        f,
                        "the file is truncated: its header (file_size) promises {promised} bytes, \
                         the file has {len} (an interrupted copy or download?)"
                    )
                } else {
                    write!(
                        f,
                        "the file has {len} bytes, {} more than its header (file_size) promises \
                         ({promised}): bytes were appended or the header is damaged",
                        len as u64 - promised
                    )
                }
            }
            DamagedHeader => write!(
                f,
                "the header is damaged: its checksum (bytes {HEADER_CHECKSUM_AT}..{}) does not \
                 match bytes 0..{HEADER_CHECKSUM_AT}; rebake or copy the file again",
                HEADER_CHECKSUM_AT + 8
            ),
            DamagedDirectory => write!(
                f,
                "the section directory is damaged: its checksum (header bytes \
                 {DIRECTORY_CHECKSUM_AT}..{}) does not match; rebake or copy the file again",
                DIRECTORY_CHECKSUM_AT + 8
            ),
            UnknownFlags { bits } => write!(
                f,
                "header flags {bits:#x} are not defined in this format version (unsupported)"
            ),
            DirectoryOutOfRange { end, len } => write!(
                f,
                "the section directory ends at byte {end} but the file has {len} bytes"
            ),
            BadEntryField {
                section,
                field,
                value,
            } => write!(
                f,
                "section {section}: field {field} has the invalid value {value}"
            ),
            BadAxis {
                section,
                axis,
                reason,
            } => write!(f, "section {section}: axis {axis}: {reason}"),
            SectionOutOfRange { section, end, len } => write!(
                f,
                "section {section} ends at byte {end} but the file has {len} bytes"
            ),
            SectionSizeMismatch {
                section,
                expected,
                length,
            } => write!(
                f,
                "section {section} records {length} bytes but its axes and channels need {expected}"
            ),
            Overlap { a, b } => {
                if b == u32::MAX {
                    write!(f, "section {a} overlaps the header or the directory")
                } else {
                    write!(f, "sections {a} and {b} overlap")
                }
            }
        }
    }
}

fn sub(bytes: &[u8], at: usize, n: usize) -> Option<&[u8]> {
    bytes.get(at..at.checked_add(n)?)
}
fn u16_at(b: &[u8], at: usize) -> u16 {
    sub(b, at, 2).map_or(0, |s| u16::from_le_bytes([s[0], s[1]]))
}
fn u32_at(b: &[u8], at: usize) -> u32 {
    sub(b, at, 4).map_or(0, |s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}
fn u64_at(b: &[u8], at: usize) -> u64 {
    sub(b, at, 8).map_or(0, |s| {
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        u64::from_le_bytes(a)
    })
}
fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_bits(u64_at(b, at))
}

/// Decodes and checks the header (magic, endianness, version, its own and
/// the directory's checksums when sealed, sizes, flags).
pub fn parse_header(bytes: &[u8]) -> Result<Header, LayoutError> {
    if bytes.len() < HEADER_SIZE {
        return Err(LayoutError::TooShort { len: bytes.len() });
    }
    if bytes[0..8] != MAGIC {
        return Err(LayoutError::BadMagic);
    }
    let marker = u32_at(bytes, 8);
    if marker != ENDIAN_MARKER {
        return Err(LayoutError::WrongEndianness { marker });
    }
    let (major, minor) = (u16_at(bytes, 12), u16_at(bytes, 14));
    if major > FORMAT_MAJOR {
        return Err(LayoutError::NewerMajor { major, minor });
    }
    if major == 0 {
        return Err(LayoutError::BadHeaderField {
            field: "format_major",
            value: 0,
        });
    }
    // Format 1.1 seals the header: a damaged byte in it says so before any
    // field it garbles is read.
    if !header_seal_holds(bytes, minor) {
        return Err(LayoutError::DamagedHeader);
    }
    let header_size = u32_at(bytes, 16);
    if header_size as usize != HEADER_SIZE {
        return Err(LayoutError::BadHeaderField {
            field: "header_size",
            value: header_size as u64,
        });
    }
    let section_count = u32_at(bytes, 20);
    if section_count as usize > MAX_SECTIONS {
        return Err(LayoutError::BadHeaderField {
            field: "section_count",
            value: section_count as u64,
        });
    }
    let directory_offset = u64_at(bytes, 24);
    let file_size = u64_at(bytes, 32);
    if file_size != bytes.len() as u64 {
        return Err(LayoutError::FileSize {
            promised: file_size,
            len: bytes.len(),
        });
    }
    let flags = u64_at(bytes, 40);
    if flags & !KNOWN_FLAGS != 0 {
        return Err(LayoutError::UnknownFlags {
            bits: flags & !KNOWN_FLAGS,
        });
    }
    let mut bake_tool_version = [0u8; 16];
    bake_tool_version.copy_from_slice(&bytes[48..64]);
    let description_hash = u64_at(bytes, 64);
    let dir_end = (section_count as u64)
        .checked_mul(ENTRY_SIZE as u64)
        .and_then(|n| n.checked_add(directory_offset))
        .unwrap_or(u64::MAX);
    if directory_offset < HEADER_SIZE as u64 || dir_end > bytes.len() as u64 {
        return Err(LayoutError::DirectoryOutOfRange {
            end: dir_end,
            len: bytes.len(),
        });
    }
    if !directory_seal_holds(bytes, minor, directory_offset as usize, dir_end as usize) {
        return Err(LayoutError::DamagedDirectory);
    }
    Ok(Header {
        major,
        minor,
        section_count,
        directory_offset,
        file_size,
        flags,
        bake_tool_version,
        description_hash,
    })
}

/// Decodes and checks directory entry `index` (fields, axes, range,
/// alignment, size). Overlaps are checked by [`check_no_overlap`].
pub fn parse_entry(bytes: &[u8], header: &Header, index: u32) -> Result<SectionEntry, LayoutError> {
    let at = header.directory_offset as usize + index as usize * ENTRY_SIZE;
    let Some(e) = sub(bytes, at, ENTRY_SIZE) else {
        return Err(LayoutError::DirectoryOutOfRange {
            end: (at + ENTRY_SIZE) as u64,
            len: bytes.len(),
        });
    };
    let bad = |field: &'static str, value: u64| LayoutError::BadEntryField {
        section: index,
        field,
        value,
    };
    let kind = u32_at(e, 0);
    let element = u16_at(e, 4);
    let layout = u16_at(e, 6);
    let channel_count = u32_at(e, 8);
    let axis_count = u32_at(e, 12);
    let tag = u32_at(e, 16);
    let encoding = u32_at(e, 20);
    if ValueEncoding::from_code(encoding).is_none() {
        return Err(bad("value_encoding", encoding as u64));
    }
    let offset = u64_at(e, 24);
    let length = u64_at(e, 32);
    let checksum = u64_at(e, 40);
    let Some(el) = ElementType::from_code(element) else {
        return Err(bad("element_type", element as u64));
    };
    if ChannelLayout::from_code(layout).is_none() {
        return Err(bad("channel_layout", layout as u64));
    }
    if axis_count as usize > MAX_AXES {
        return Err(bad("axis_count", axis_count as u64));
    }
    if channel_count == 0 || channel_count > MAX_AXIS_COUNT {
        return Err(bad("channel_count", channel_count as u64));
    }
    if offset % SECTION_ALIGN as u64 != 0 {
        return Err(bad("offset (not 64-byte aligned)", offset));
    }
    let end = offset.saturating_add(length);
    if end > bytes.len() as u64 {
        return Err(LayoutError::SectionOutOfRange {
            section: index,
            end,
            len: bytes.len(),
        });
    }
    let mut axes = [Axis {
        count: 1,
        mapping: AxisMapping::Index,
        lo: 0.0,
        hi: 0.0,
    }; MAX_AXES];
    let mut nodes: u64 = 1;
    for (a, axis) in axes.iter_mut().enumerate().take(axis_count as usize) {
        *axis = parse_axis(e, index, a as u32)?;
        nodes = nodes
            .checked_mul(axis.count as u64)
            .ok_or(LayoutError::BadAxis {
                section: index,
                axis: a as u32,
                reason: "node count overflows",
            })?;
    }
    let expected = nodes
        .checked_mul(channel_count as u64)
        .and_then(|n| n.checked_mul(el.size() as u64))
        .unwrap_or(u64::MAX);
    if el != ElementType::Bytes && expected != length {
        return Err(LayoutError::SectionSizeMismatch {
            section: index,
            expected,
            length,
        });
    }
    Ok(SectionEntry {
        kind,
        element,
        channels_layout: layout,
        channel_count,
        axis_count,
        tag,
        encoding,
        offset,
        length,
        checksum,
        axes,
    })
}

/// Axis `a` of entry `e` (section `index`): its node count (1 to
/// [`MAX_AXIS_COUNT`]), a known mapping kind and a finite range, not
/// empty or reversed (index axes excepted; a linear axis of one node may
/// have lo = hi; an azimuth core axis has 0 ≤ lo ≤ 1 and hi = √(1 + lo²)).
fn parse_axis(e: &[u8], index: u32, a: u32) -> Result<Axis, LayoutError> {
    let base = 48 + a as usize * 24;
    let count = u32_at(e, base);
    let mapping = u32_at(e, base + 4);
    let lo = f64_at(e, base + 8);
    let hi = f64_at(e, base + 16);
    let axis_err = |reason: &'static str| LayoutError::BadAxis {
        section: index,
        axis: a,
        reason,
    };
    if count == 0 {
        return Err(axis_err("zero nodes"));
    }
    if count > MAX_AXIS_COUNT {
        return Err(axis_err("more than 65536 nodes"));
    }
    let Some(mapping) = AxisMapping::from_code(mapping) else {
        return Err(axis_err("unknown mapping kind"));
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(axis_err("range is NaN or infinite"));
    }
    if mapping != AxisMapping::Index && !(hi > lo) && mapping != AxisMapping::Linear {
        return Err(axis_err("range is empty or reversed"));
    }
    if mapping == AxisMapping::AzimuthCore
        && !((0.0..=1.0).contains(&lo)
            && (hi - crate::real::Real::sqrt(1.0 + lo * lo)).abs() <= 1e-9)
    {
        return Err(axis_err(
            "azimuth core range wants 0 <= lo <= 1 and hi = sqrt(1 + lo^2)",
        ));
    }
    if mapping == AxisMapping::Linear && hi == lo && count > 1 {
        return Err(axis_err("range is empty"));
    }
    Ok(Axis {
        count,
        mapping,
        lo,
        hi,
    })
}

/// Checks that no two sections overlap each other or the header and
/// directory. Quadratic in the section count (≤ [`MAX_SECTIONS`]); needs no
/// allocation.
pub fn check_no_overlap(
    header: &Header,
    entries: impl Fn(u32) -> SectionEntry,
) -> Result<(), LayoutError> {
    let dir_end = header.directory_offset + header.section_count as u64 * ENTRY_SIZE as u64;
    for i in 0..header.section_count {
        let a = entries(i);
        if a.length > 0 && a.offset < dir_end {
            return Err(LayoutError::Overlap { a: i, b: u32::MAX });
        }
        for j in 0..i {
            let b = entries(j);
            if a.length > 0
                && b.length > 0
                && a.offset < b.offset + b.length
                && b.offset < a.offset + a.length
            {
                return Err(LayoutError::Overlap { a: j, b: i });
            }
        }
    }
    Ok(())
}

/// FNV-1a 64-bit hash (section checksums, description hash).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Encodes a header.
pub fn encode_header(h: &Header) -> [u8; HEADER_SIZE] {
    let mut b = [0u8; HEADER_SIZE];
    b[0..8].copy_from_slice(&MAGIC);
    b[8..12].copy_from_slice(&ENDIAN_MARKER.to_le_bytes());
    b[12..14].copy_from_slice(&h.major.to_le_bytes());
    b[14..16].copy_from_slice(&h.minor.to_le_bytes());
    b[16..20].copy_from_slice(&(HEADER_SIZE as u32).to_le_bytes());
    b[20..24].copy_from_slice(&h.section_count.to_le_bytes());
    b[24..32].copy_from_slice(&h.directory_offset.to_le_bytes());
    b[32..40].copy_from_slice(&h.file_size.to_le_bytes());
    b[40..48].copy_from_slice(&h.flags.to_le_bytes());
    b[48..64].copy_from_slice(&h.bake_tool_version);
    b[64..72].copy_from_slice(&h.description_hash.to_le_bytes());
    b
}

/// Offset of the directory checksum in the header (format 1.1): FNV-1a 64
/// of the directory's bytes (0 in 1.0 files: not checked).
pub const DIRECTORY_CHECKSUM_AT: usize = 72;
/// Offset of the header checksum (format 1.1): FNV-1a 64 of header bytes
/// 0..80, which include the directory checksum (0 in 1.0 files).
pub const HEADER_CHECKSUM_AT: usize = 80;

/// Writes the directory and header checksums of a complete file (the last
/// step of encoding). Does nothing to bytes too short to hold a header.
pub fn seal(bytes: &mut [u8], directory_offset: usize, section_count: usize) {
    let end = directory_offset + section_count * ENTRY_SIZE;
    if bytes.len() < HEADER_SIZE || end > bytes.len() {
        return;
    }
    let d = fnv1a64(&bytes[directory_offset..end]);
    bytes[DIRECTORY_CHECKSUM_AT..DIRECTORY_CHECKSUM_AT + 8].copy_from_slice(&d.to_le_bytes());
    let h = fnv1a64(&bytes[0..HEADER_CHECKSUM_AT]);
    bytes[HEADER_CHECKSUM_AT..HEADER_CHECKSUM_AT + 8].copy_from_slice(&h.to_le_bytes());
}

/// Whether a 1.0 file (minor 0) left both checksums out (0): not checked.
fn unsealed(bytes: &[u8], minor: u16) -> bool {
    minor == 0
        && u64_at(bytes, HEADER_CHECKSUM_AT) == 0
        && u64_at(bytes, DIRECTORY_CHECKSUM_AT) == 0
}

/// The header checksum written by [`seal`] matches bytes 0..80 (or the
/// file is an unsealed 1.0 one). `bytes` holds at least the header.
fn header_seal_holds(bytes: &[u8], minor: u16) -> bool {
    unsealed(bytes, minor)
        || fnv1a64(&bytes[0..HEADER_CHECKSUM_AT]) == u64_at(bytes, HEADER_CHECKSUM_AT)
}

/// The directory checksum written by [`seal`] matches the directory at
/// `start..end` (or the file is an unsealed 1.0 one).
fn directory_seal_holds(bytes: &[u8], minor: u16, start: usize, end: usize) -> bool {
    unsealed(bytes, minor)
        || bytes
            .get(start..end)
            .is_some_and(|d| fnv1a64(d) == u64_at(bytes, DIRECTORY_CHECKSUM_AT))
}

/// Checks the header and directory checksums written by [`seal`]; files
/// without them (format 1.0, both zero) pass. `Err` names which failed.
/// ([`parse_header`] checks both already; this is for bytes whose header
/// was parsed elsewhere.)
pub fn check_seal(bytes: &[u8], header: &Header) -> Result<(), &'static str> {
    if bytes.len() < HEADER_SIZE || !header_seal_holds(bytes, header.minor) {
        return Err("header");
    }
    let start = header.directory_offset as usize;
    let end = start.saturating_add(header.section_count as usize * ENTRY_SIZE);
    if directory_seal_holds(bytes, header.minor, start, end) {
        Ok(())
    } else {
        Err("directory")
    }
}

/// Encodes a directory entry.
pub fn encode_entry(e: &SectionEntry) -> [u8; ENTRY_SIZE] {
    let mut b = [0u8; ENTRY_SIZE];
    b[0..4].copy_from_slice(&e.kind.to_le_bytes());
    b[4..6].copy_from_slice(&e.element.to_le_bytes());
    b[6..8].copy_from_slice(&e.channels_layout.to_le_bytes());
    b[8..12].copy_from_slice(&e.channel_count.to_le_bytes());
    b[12..16].copy_from_slice(&e.axis_count.to_le_bytes());
    b[16..20].copy_from_slice(&e.tag.to_le_bytes());
    b[20..24].copy_from_slice(&e.encoding.to_le_bytes());
    b[24..32].copy_from_slice(&e.offset.to_le_bytes());
    b[32..40].copy_from_slice(&e.length.to_le_bytes());
    b[40..48].copy_from_slice(&e.checksum.to_le_bytes());
    for (a, axis) in e.axes.iter().enumerate().take(e.axis_count as usize) {
        let base = 48 + a * 24;
        b[base..base + 4].copy_from_slice(&axis.count.to_le_bytes());
        b[base + 4..base + 8].copy_from_slice(&(axis.mapping as u32).to_le_bytes());
        b[base + 8..base + 16].copy_from_slice(&axis.lo.to_le_bytes());
        b[base + 16..base + 24].copy_from_slice(&axis.hi.to_le_bytes());
    }
    b
}
