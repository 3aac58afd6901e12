//! Writing `*.skytab` files (layout in `skytables_formats::layout` and
//! `data-schema.md`) atomically, and reading them back for `inspect`.

use serde::Serialize;
use skytables_formats::layout::{
    self, ElementType, FORMAT_MAJOR, FORMAT_MINOR, HEADER_SIZE, Header, MAX_AXES, SECTION_ALIGN,
    SectionEntry,
};
use skytables_formats::layout::{Axis, ChannelLayout, SectionKind};
use skytables_formats::spec::Channels as SpecChannels;
use std::io::Write;
use std::path::Path;

/// The bake tool's version as stored in the header (16 ASCII bytes).
pub fn tool_version() -> [u8; 16] {
    let mut v = [0u8; 16];
    let s = concat!("sky-bake ", env!("CARGO_PKG_VERSION"));
    let n = s.len().min(16);
    v[..n].copy_from_slice(&s.as_bytes()[..n]);
    v
}

/// Storage precision of a file's grid tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Storage {
    /// Every table in f32.
    #[default]
    F32,
    /// Grid tables whose stored values fit binary16's normal range (or are
    /// zero) in f16, half the bytes; the rest (constants, directions, and
    /// grids with values f16 would flush to subnormals) stay f32.
    F16,
}

/// One table ready to write.
#[derive(Debug, Clone)]
pub struct SectionData {
    /// Kind.
    pub kind: SectionKind,
    /// Channel layout.
    pub layout: ChannelLayout,
    /// Channels per node.
    pub channels: u32,
    /// Kind-specific tag.
    pub tag: u32,
    /// Store ln(max(v, LOG_FLOOR)) instead of v (values stay linear here).
    pub log: bool,
    /// Axes, slowest first.
    pub axes: Vec<Axis>,
    /// f32 values (empty for metadata).
    pub values: Vec<f32>,
    /// Bytes (metadata only).
    pub bytes: Vec<u8>,
    /// Short name (EXR file name).
    pub name: String,
}

impl SectionData {
    /// A table or constants section of `kind`, shaped by its spec
    /// (`skytables_formats::spec`): the axes must have the spec's mapping
    /// kinds, counts and ranges, the channels its rule. A section that
    /// does not is a bug in the bake, stopped here before a file is written
    /// (the runtime would refuse it, naming the field).
    #[allow(clippy::too_many_arguments)]
    pub fn table(
        kind: SectionKind,
        layout: ChannelLayout,
        channels: u32,
        tag: u32,
        log: bool,
        axes: impl Into<Vec<Axis>>,
        values: Vec<f32>,
        name: impl Into<String>,
    ) -> Self {
        let axes: Vec<Axis> = axes.into();
        let spec = skytables_formats::spec::spec_of(kind);
        let name = name.into();
        assert_eq!(
            axes.len(),
            spec.axes.len(),
            "{name}: axis count against the spec"
        );
        for (i, (a, want)) in axes.iter().zip(spec.axes).enumerate() {
            assert!(
                want.allows(a),
                "{name}: axis {i} ({}) {a:?} does not meet the spec {want:?}",
                want.name
            );
        }
        let layout_ok = spec.channels != SpecChannels::Bytes
            && spec.channels.allows_layout(Some(layout))
            && spec.channels.allows_count(Some(layout), channels);
        assert!(
            layout_ok,
            "{name}: channels {layout:?} × {channels} against the spec {:?}",
            spec.channels
        );
        SectionData {
            kind,
            layout,
            channels,
            tag,
            log,
            axes,
            values,
            bytes: Vec::new(),
            name,
        }
    }
}

fn align(x: usize) -> usize {
    x.div_ceil(SECTION_ALIGN) * SECTION_ALIGN
}

/// Serialises sections into the bytes of a file, every table in f32.
/// Deterministic: the same sections give the same bytes.
pub fn encode(sections: &[SectionData], description: &str) -> Vec<u8> {
    encode_with(sections, description, Storage::F32)
}

/// Whether a section is stored in f16 under [`Storage::F16`]: grid tables
/// (not the constants: sun, phases, sun disk, voxel directions) that are
/// log-encoded (any |ln v| ≤ 65504: the absolute rounding of the logarithm,
/// at most 2⁻¹¹|ln v|, is the relative error of v) or whose linear values
/// are all zero or in binary16's normal range (|v| in [2⁻¹⁴, 65504]: 0.05 %
/// relative rounding everywhere; smaller values would become subnormals
/// and lose their relative precision, so such tables stay f32).
fn stored_f16(kind: layout::SectionKind, log: bool, stored: &[f32]) -> bool {
    let grid =
        skytables_formats::spec::spec_of(kind).storage == skytables_formats::spec::Storage::Grid;
    if !grid {
        return false;
    }
    if log {
        return stored.iter().all(|v| v.abs() <= 65_504.0);
    }
    stored
        .iter()
        .all(|v| *v == 0.0 || (v.abs() >= 1.0 / 16_384.0 && v.abs() <= 65_504.0))
}

/// [`encode`] with the grid tables' precision chosen by `storage`.
pub fn encode_with(sections: &[SectionData], description: &str, storage: Storage) -> Vec<u8> {
    let dir_offset = HEADER_SIZE;
    let mut offset = align(dir_offset + sections.len() * layout::ENTRY_SIZE);
    let mut entries = Vec::new();
    let mut payloads: Vec<Vec<u8>> = Vec::new();
    for s in sections {
        let (bytes, element) = if s.kind == layout::SectionKind::Metadata {
            (s.bytes.clone(), ElementType::Bytes)
        } else {
            let stored: Vec<f32> = s
                .values
                .iter()
                .map(|v| {
                    if s.log {
                        (*v as f64).max(layout::LOG_FLOOR).ln() as f32
                    } else {
                        *v
                    }
                })
                .collect();
            if storage == Storage::F16 && stored_f16(s.kind, s.log, &stored) {
                let mut b = Vec::with_capacity(stored.len() * 2);
                for v in &stored {
                    b.extend_from_slice(&skytables_formats::half::f32_to_f16(*v).to_le_bytes());
                }
                (b, ElementType::F16)
            } else {
                let mut b = Vec::with_capacity(stored.len() * 4);
                for v in &stored {
                    b.extend_from_slice(&v.to_le_bytes());
                }
                (b, ElementType::F32)
            }
        };
        let mut axes = [layout::Axis {
            count: 1,
            mapping: layout::AxisMapping::Index,
            lo: 0.0,
            hi: 0.0,
        }; MAX_AXES];
        for (a, ax) in s.axes.iter().enumerate() {
            axes[a] = *ax;
        }
        entries.push(SectionEntry {
            kind: s.kind as u32,
            element: element as u16,
            channels_layout: s.layout as u16,
            channel_count: s.channels,
            axis_count: s.axes.len() as u32,
            tag: s.tag,
            encoding: if s.log {
                layout::ValueEncoding::Log as u32
            } else {
                layout::ValueEncoding::Linear as u32
            },
            offset: offset as u64,
            length: bytes.len() as u64,
            checksum: layout::fnv1a64(&bytes),
            axes,
        });
        offset = align(offset + bytes.len());
        payloads.push(bytes);
    }
    let file_size = entries
        .last()
        .map(|e| (e.offset + e.length) as usize)
        .unwrap_or(dir_offset);
    let header = Header {
        major: FORMAT_MAJOR,
        minor: FORMAT_MINOR,
        section_count: sections.len() as u32,
        directory_offset: dir_offset as u64,
        file_size: file_size as u64,
        flags: 0,
        bake_tool_version: tool_version(),
        description_hash: layout::fnv1a64(description.as_bytes()),
    };
    assemble(&header, &entries, &payloads)
}

/// The bytes of a file: `header` (its `file_size` and `directory_offset`
/// set), the directory of `entries` and each entry's payload at its offset,
/// sealed with the directory and header checksums.
fn assemble(header: &Header, entries: &[SectionEntry], payloads: &[Vec<u8>]) -> Vec<u8> {
    let dir_offset = header.directory_offset as usize;
    let mut out = vec![0u8; header.file_size as usize];
    out[..HEADER_SIZE].copy_from_slice(&layout::encode_header(header));
    for (i, e) in entries.iter().enumerate() {
        let at = dir_offset + i * layout::ENTRY_SIZE;
        out[at..at + layout::ENTRY_SIZE].copy_from_slice(&layout::encode_entry(e));
        out[e.offset as usize..(e.offset + e.length) as usize].copy_from_slice(&payloads[i]);
    }
    layout::seal(&mut out, dir_offset, entries.len());
    out
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// folder, flushed and synced, then renamed over the target. On any error
/// the temporary file is removed and the target is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    remove_stale_temporaries(dir, &name);
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    // Test hook (crash-safety tests): write in 64 KiB pieces 2 ms apart so
    // a test can kill the process mid-write.
    let slow = std::env::var_os("SKYTABLES_TEST_SLOW_WRITE").is_some();
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        if slow {
            for chunk in bytes.chunks(64 * 1024) {
                f.write_all(chunk)?;
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        } else {
            f.write_all(bytes)?;
        }
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // Make the rename itself durable.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Removes `.NAME.tmpPID` files left in `dir` by bakes that were killed
/// (their process no longer exists; Linux `/proc` check, elsewhere none
/// are removed).
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let prefix = format!(".{name}.tmp");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = file
            .strip_prefix(&prefix)
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        let proc_dir = Path::new("/proc");
        if proc_dir.exists() && !proc_dir.join(pid.to_string()).exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A parsed file (for inspect and tests): header and entries.
pub struct Parsed {
    /// Header.
    pub header: Header,
    /// Entries.
    pub entries: Vec<SectionEntry>,
}

/// Parses and checks the structure of a file.
pub fn parse(bytes: &[u8]) -> Result<Parsed, layout::LayoutError> {
    let header = layout::parse_header(bytes)?;
    let mut entries = Vec::new();
    for i in 0..header.section_count {
        entries.push(layout::parse_entry(bytes, &header, i)?);
    }
    layout::check_no_overlap(&header, |i| entries[i as usize])?;
    Ok(Parsed { header, entries })
}

/// The bake description (the metadata section's JSON) of a file, if it
/// parses and has one.
pub fn description(bytes: &[u8]) -> Option<serde_json::Value> {
    let parsed = parse(bytes).ok()?;
    let e = parsed
        .entries
        .iter()
        .find(|e| layout::SectionKind::from_code(e.kind) == Some(layout::SectionKind::Metadata))?;
    let data = bytes.get(e.offset as usize..(e.offset + e.length) as usize)?;
    serde_json::from_slice(data).ok()
}

/// The values of a section as f32 (f16 sections widened).
pub fn section_f32(bytes: &[u8], e: &SectionEntry) -> Vec<f32> {
    let data = &bytes[e.offset as usize..(e.offset + e.length) as usize];
    if ElementType::from_code(e.element) == Some(ElementType::F16) {
        return data
            .chunks_exact(2)
            .map(|c| skytables_formats::half::f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
            .collect();
    }
    data.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// The same file with every f16 section widened to f32 (exactly; offsets,
/// lengths and checksums rewritten), for tools that evaluate a file many
/// times through [`skytables_runtime::Sky::from_bytes`]. Files without f16
/// sections come back borrowed, unchanged.
pub fn widen_f16(bytes: &[u8]) -> Result<std::borrow::Cow<'_, [u8]>, layout::LayoutError> {
    let parsed = parse(bytes)?;
    if !parsed
        .entries
        .iter()
        .any(|e| ElementType::from_code(e.element) == Some(ElementType::F16))
    {
        return Ok(std::borrow::Cow::Borrowed(bytes));
    }
    let dir_offset = parsed.header.directory_offset as usize;
    let mut offset = align(dir_offset + parsed.entries.len() * layout::ENTRY_SIZE);
    let mut entries = Vec::new();
    let mut payloads = Vec::new();
    for e in &parsed.entries {
        let data = &bytes[e.offset as usize..(e.offset + e.length) as usize];
        let mut e = *e;
        let payload = if ElementType::from_code(e.element) == Some(ElementType::F16) {
            let mut b = Vec::with_capacity(data.len() * 2);
            for v in section_f32(bytes, &e) {
                b.extend_from_slice(&v.to_le_bytes());
            }
            e.element = ElementType::F32 as u16;
            e.checksum = layout::fnv1a64(&b);
            b
        } else {
            data.to_vec()
        };
        e.offset = offset as u64;
        e.length = payload.len() as u64;
        offset = align(offset + payload.len());
        entries.push(e);
        payloads.push(payload);
    }
    let file_size = entries
        .last()
        .map(|e| (e.offset + e.length) as usize)
        .unwrap_or(dir_offset);
    let mut header = parsed.header;
    header.file_size = file_size as u64;
    Ok(std::borrow::Cow::Owned(assemble(
        &header, &entries, &payloads,
    )))
}

/// A file read for the runtime: 4-byte-aligned bytes and the buffer its
/// f16 tables widen into ([`skytables_runtime::Sky::from_bytes_expanded`]).
pub struct Loaded {
    words: Vec<u32>,
    len: usize,
    expanded: Vec<f32>,
}

impl Loaded {
    /// Copies `bytes` into an aligned buffer and sizes the expansion buffer.
    pub fn new(bytes: &[u8]) -> Self {
        let words = aligned_words(bytes);
        let n = skytables_runtime::Sky::expanded_len(bytes).unwrap_or(0);
        Loaded {
            words,
            len: bytes.len(),
            expanded: vec![0.0; n],
        }
    }

    /// Opens the tables through the runtime (widening f16 tables).
    pub fn sky(&mut self) -> Result<skytables_runtime::Sky<'_>, skytables_runtime::LoadError> {
        let bytes = aligned_bytes(&self.words, self.len);
        skytables_runtime::Sky::from_bytes_expanded(bytes, &mut self.expanded)
    }
}

/// A copy of `bytes` in a 4-byte-aligned buffer (the runtime casts f32
/// sections in place): view it with [`aligned_bytes`].
pub fn aligned_words(bytes: &[u8]) -> Vec<u32> {
    let mut words = vec![0u32; bytes.len().div_ceil(4)];
    bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
    words
}

/// The first `len` bytes of a buffer made by [`aligned_words`].
pub fn aligned_bytes(words: &[u32], len: usize) -> &[u8] {
    &bytemuck::cast_slice::<u32, u8>(words)[..len]
}
