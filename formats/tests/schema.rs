//! `data-schema.md`'s table of section kinds says what the specs in
//! `skytables_formats::spec` say: each kind's name, its axes' mapping codes
//! in order, and its channels.

use skytables_formats::layout::SectionKind;
use skytables_formats::spec::{Channels, SPECS, spec_of};

const SCHEMA: &str = include_str!("../../data-schema.md");

/// The mapping codes written in an axes cell: every "(N)" or "(N; …)".
fn codes(cell: &str) -> Vec<u32> {
    cell.split('(')
        .skip(1)
        .filter_map(|part| {
            let digits: String = part.chars().take_while(|c| c.is_ascii_digit()).collect();
            let rest = &part[digits.len()..];
            (!digits.is_empty() && (rest.starts_with(')') || rest.starts_with(';')))
                .then(|| digits.parse().unwrap())
        })
        .collect()
}

#[test]
fn the_schema_table_matches_the_specs() {
    let table = SCHEMA
        .split("## Section kinds")
        .nth(1)
        .expect("a Section kinds heading");
    let rows: Vec<Vec<&str>> = table
        .lines()
        .filter(|l| {
            l.starts_with("| ")
                && l.split('|')
                    .nth(1)
                    .is_some_and(|c| c.trim().parse::<u32>().is_ok())
        })
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), SPECS.len(), "one row per kind");
    let mut previous: Vec<u32> = Vec::new();
    let mut by_kind: Vec<Vec<u32>> = Vec::new();
    for row in &rows {
        let (code, name, axes, channels) = (row[1], row[2], row[3], row[4]);
        let code: u32 = code.parse().unwrap();
        let kind = SectionKind::from_code(code).expect("a known kind");
        let spec = spec_of(kind);
        let name = name
            .trim_end_matches(" (1.1)")
            .trim_end_matches(" (1.2)")
            .trim_end_matches(" (1.3)")
            .trim_end_matches(" (1.9)");
        assert_eq!(name, kind.name(), "kind {code}'s name");
        let written = if let Some(k) = axes.strip_prefix("same axes as ") {
            let k: usize = k.split(',').next().unwrap().trim().parse().unwrap();
            by_kind[k - 1].clone()
        } else if axes == "same" {
            previous.clone()
        } else if axes == "none" {
            Vec::new()
        } else {
            codes(axes)
        };
        let want: Vec<u32> = spec.axes.iter().map(|a| a.mapping as u32).collect();
        assert_eq!(
            written, want,
            "kind {code} ({name}): the axes' mapping codes"
        );
        let channels_ok = match spec.channels {
            Channels::Bytes => channels == "bytes",
            Channels::Colour => channels == "3 or N",
            Channels::PerConstituent => channels.starts_with("one per constituent"),
            Channels::ConstituentFields => channels.starts_with("one field per constituent"),
            Channels::Fields(k) => channels.starts_with(&format!("{k} fields")),
        };
        assert!(
            channels_ok,
            "kind {code} ({name}): channels `{channels}` against {:?}",
            spec.channels
        );
        previous = written.clone();
        by_kind.push(written);
    }
}

#[test]
fn the_codes_of_an_axes_cell_are_read_in_order() {
    assert_eq!(
        codes("sun cosine (4), radius (2) up to min(a, b), index (8; k)"),
        vec![4, 2, 8]
    );
    assert_eq!(codes("index (7 rows)"), Vec::<u32>::new());
}
