//! Writing `*.skytab` files (layout in `skytables_formats::layout` and
//! `data-schema.md`) atomically, and reading them back for `inspect`.

use crate::tables::bake::SectionData;
use skytables_formats::layout::{
    self, ElementType, FORMAT_MAJOR, FORMAT_MINOR, HEADER_SIZE, Header, MAX_AXES, SECTION_ALIGN,
    SectionEntry,
};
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

fn align(x: usize) -> usize {
    x.div_ceil(SECTION_ALIGN) * SECTION_ALIGN
}

/// Serialises sections into the bytes of a file. Deterministic: the same
/// sections give the same bytes.
pub fn encode(sections: &[SectionData], description: &str) -> Vec<u8> {
    let dir_offset = HEADER_SIZE;
    let mut offset = align(dir_offset + sections.len() * layout::ENTRY_SIZE);
    let mut entries = Vec::new();
    let mut payloads: Vec<Vec<u8>> = Vec::new();
    for s in sections {
        let (bytes, element) = if s.kind == layout::SectionKind::Metadata {
            (s.bytes.clone(), ElementType::Bytes)
        } else {
            let mut b = Vec::with_capacity(s.values.len() * 4);
            for v in &s.values {
                let stored = if s.log {
                    (*v as f64).max(layout::LOG_FLOOR).ln() as f32
                } else {
                    *v
                };
                b.extend_from_slice(&stored.to_le_bytes());
            }
            (b, ElementType::F32)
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
    let mut out = vec![0u8; file_size];
    out[..HEADER_SIZE].copy_from_slice(&layout::encode_header(&header));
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

/// The f32 values of a section.
pub fn section_f32(bytes: &[u8], e: &SectionEntry) -> Vec<f32> {
    bytes[e.offset as usize..(e.offset + e.length) as usize]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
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
