//! The accepted range of every numeric `sky-bake` flag, in one table: the
//! CLI refuses a value outside it (exit 1, a message naming the flag, the
//! value and the range) instead of clamping it silently, and the README's
//! range table is generated from it (`markdown_table`; a test holds the
//! README to it).
//!
//! Units are the flags' own (metres, degrees, counts); the bake converts
//! to SI radians after the check.

/// One flag's accepted range, `lo ..= hi` (or `lo < v` when `lo_open`).
#[derive(Debug, Clone, Copy)]
pub struct FlagRange {
    /// The flag without its dashes (batch CSV columns use it with
    /// underscores).
    pub flag: &'static str,
    /// Lowest value accepted.
    pub lo: f64,
    /// Highest value accepted.
    pub hi: f64,
    /// Whether `lo` itself is refused.
    pub lo_open: bool,
    /// Whether `hi` itself is refused.
    pub hi_open: bool,
    /// The commands that take it.
    pub commands: &'static str,
    /// Why the range ends where it does.
    pub why: &'static str,
}

const fn closed(
    flag: &'static str,
    lo: f64,
    hi: f64,
    commands: &'static str,
    why: &'static str,
) -> FlagRange {
    FlagRange {
        flag,
        lo,
        hi,
        lo_open: false,
        hi_open: false,
        commands,
        why,
    }
}

const fn open_low(
    flag: &'static str,
    lo: f64,
    hi: f64,
    commands: &'static str,
    why: &'static str,
) -> FlagRange {
    FlagRange {
        lo_open: true,
        ..closed(flag, lo, hi, commands, why)
    }
}

/// The runtime's far radius (`skytables_runtime::FAR_RADIUS_M`, 10⁹ m): a
/// viewer farther than it is in space at an infinite distance, so no flag
/// places one beyond it.
pub const FAR_ALTITUDE_M: f64 = 1e9;

const GEOMETRY: &str = "probe, query";
const FOG: &str = "probe-fog, query-fog";

/// Every numeric flag's range. Counts are checked as numbers too (a
/// `--max-order 0` is refused, not raised to 1).
pub const FLAG_RANGES: &[FlagRange] = &[
    closed(
        "altitude-m",
        0.0,
        FAR_ALTITUDE_M,
        "probe, query, render",
        "the ground to the runtime's far radius, 10⁹ m: farther viewers are in space at infinity",
    ),
    closed(
        "sun-zenith-deg",
        0.0,
        180.0,
        "probe, query, probe-fog, query-fog",
        "a zenith angle",
    ),
    closed("view-zenith-deg", 0.0, 180.0, GEOMETRY, "a zenith angle"),
    closed(
        "azimuth-deg",
        -360.0,
        360.0,
        "probe, query, probe-fog, query-fog",
        "one turn either way",
    ),
    closed(
        "camera-altitude-m",
        0.0,
        FAR_ALTITUDE_M,
        FOG,
        "as --altitude-m",
    ),
    closed(
        "target-altitude-m",
        0.0,
        FAR_ALTITUDE_M,
        FOG,
        "as --altitude-m",
    ),
    closed(
        "distance-m",
        0.0,
        2.0e7,
        FOG,
        "a great-circle distance: at most half way round the Earth",
    ),
    open_low(
        "max-altitude-m",
        0.0,
        FAR_ALTITUDE_M,
        "bake",
        "above the atmosphere's top the tables cover all of it",
    ),
    FlagRange {
        flag: "min-sun-elevation-deg",
        lo: -90.0,
        hi: 90.0,
        lo_open: false,
        hi_open: true,
        commands: "bake",
        why: "an elevation; 90 would leave no sun",
    },
    closed(
        "fog-distance-m",
        1.0e3,
        1.0e6,
        "bake",
        "the aerial tables spread their distance nodes over it: beyond 1 000 km they would thin the near field; the horizon from 20 km is 500 km away",
    ),
    FlagRange {
        flag: "tolerance",
        lo: 0.0,
        hi: 0.1,
        lo_open: true,
        hi_open: false,
        commands: "bake",
        why: "a share of the total; above 10 % the orders would stop at the second",
    },
    closed(
        "max-order",
        1.0,
        40.0,
        "bake",
        "1 is single scattering; 40 is the order limit",
    ),
    closed(
        "directions",
        2.0,
        1024.0,
        "bake",
        "sampling ray directions M",
    ),
    closed(
        "lines-per-direction",
        1.0,
        64.0,
        "bake",
        "lines per direction's cell",
    ),
    closed(
        "late-lines-per-direction",
        1.0,
        64.0,
        "bake",
        "lines per cell from order 3 on",
    ),
    closed(
        "spectral-bins",
        0.0,
        1024.0,
        "bake",
        "0: the atmosphere's own samples; at most as many bins as the atmosphere has samples",
    ),
    closed("threads", 1.0, 1024.0, "all", "worker threads"),
    closed(
        "samples",
        2.0,
        16_777_216.0,
        "probe, probe-fog, accuracy, render",
        "Monte Carlo paths per wavelength: two for a standard error, at most 2²⁴",
    ),
    open_low(
        "refine-to",
        0.0,
        1.0,
        "accuracy",
        "a relative standard error of Y, a fraction",
    ),
    closed(
        "refine-max-samples",
        2.0,
        16_777_216.0,
        "accuracy",
        "Monte Carlo paths per wavelength for one probe, as `--samples`",
    ),
    closed(
        "stride",
        1.0,
        520.0,
        "accuracy, evaluate",
        "every k-th of the 520 probes",
    ),
    closed("limit", 1.0, 1.0e6, "evaluate", "the first N settings"),
    closed("sun-elevation-deg", -90.0, 90.0, "render", "an elevation"),
    closed(
        "sun-azimuth-deg",
        -360.0,
        360.0,
        "render",
        "one turn either way",
    ),
    open_low(
        "fov-deg",
        0.0,
        179.0,
        "render",
        "a pinhole camera's horizontal field of view",
    ),
    closed("yaw-deg", -360.0, 360.0, "render", "one turn either way"),
    closed("pitch-deg", -90.0, 90.0, "render", "an elevation"),
    open_low("exposure", 0.0, 1.0e12, "render", "a positive multiplier"),
    closed("width", 1.0, 16384.0, "render", "pixels"),
    closed("height", 1.0, 16384.0, "render", "pixels"),
];

/// The range of `flag`, if it has one.
pub fn range_of(flag: &str) -> Option<&'static FlagRange> {
    FLAG_RANGES.iter().find(|r| r.flag == flag)
}

impl FlagRange {
    /// Whether `v` lies in the range (NaN never does).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let below = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        above && below
    }

    /// The range as text, `[lo, hi]` with `(`/`)` for open ends.
    pub fn interval(&self) -> String {
        format!(
            "{}{}, {}{}",
            if self.lo_open { "(" } else { "[" },
            number(self.lo),
            number(self.hi),
            if self.hi_open { ")" } else { "]" }
        )
    }
}

/// A number as a reader writes it: integers plainly, powers of ten as
/// 1e9.
fn number(v: f64) -> String {
    if v != 0.0 && v.abs() >= 1e6 && (v.log10().fract()).abs() < 1e-12 {
        format!(
            "{}e{}",
            if v < 0.0 { "-1" } else { "1" },
            v.abs().log10() as i32
        )
    } else if v.fract() == 0.0 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// A value as given: plainly when short, in exponent form when huge or tiny.
fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Checks `v` for flag `flag` (named `source` in the message: the flag, or
/// a batch file's line and column): the value if it is in the range, else
/// a message naming the source, the value and the range.
pub fn check(flag: &str, source: &str, v: f64) -> Result<f64, String> {
    let Some(r) = range_of(flag) else {
        return if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{source} must be a finite number, got {v}"))
        };
    };
    if r.contains(v) {
        Ok(v)
    } else {
        Err(format!(
            "{source} must be in {}, got {} ({})",
            r.interval(),
            shown(v),
            r.why
        ))
    }
}

/// The README's table of flag ranges (markdown), generated from
/// [`FLAG_RANGES`].
pub fn markdown_table() -> String {
    let mut s = String::from("| flag | range | commands | why |\n|---|---|---|---|\n");
    for r in FLAG_RANGES {
        let flag = match r.flag {
            "width" => "`--size` WIDTH".to_string(),
            "height" => "`--size` HEIGHT".to_string(),
            f => format!("`--{f}`"),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            flag,
            r.interval(),
            r.commands,
            r.why
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_hold_their_ends_and_refuse_nan() {
        for r in FLAG_RANGES {
            assert_eq!(r.contains(r.lo), !r.lo_open, "{}", r.flag);
            assert_eq!(r.contains(r.hi), !r.hi_open, "{}", r.flag);
            assert!(r.contains(0.5 * (r.lo + r.hi)), "{}", r.flag);
            assert!(!r.contains(f64::NAN), "{}", r.flag);
            assert!(!r.contains(f64::INFINITY), "{}", r.flag);
            assert!(!r.contains(f64::NEG_INFINITY), "{}", r.flag);
        }
        let names: std::collections::HashSet<_> = FLAG_RANGES.iter().map(|r| r.flag).collect();
        assert_eq!(names.len(), FLAG_RANGES.len(), "one row per flag");
    }

    #[test]
    fn the_message_names_the_flag_the_value_and_the_range() {
        let e = check("altitude-m", "--altitude-m", 1e30).unwrap_err();
        assert!(e.contains("--altitude-m"), "{e}");
        assert!(e.contains("got 1e30"), "{e}");
        assert!(e.contains("[0, 1e9]"), "{e}");
        let e = check("tolerance", "--tolerance", 0.0).unwrap_err();
        assert!(e.contains("(0, 0.1]"), "{e}");
        assert_eq!(
            check("view-zenith-deg", "--view-zenith-deg", 95.0),
            Ok(95.0)
        );
    }

    #[test]
    fn the_readme_lists_every_range() {
        let readme = include_str!("../../../README.md");
        assert!(
            readme.contains(&markdown_table()),
            "README.md's flag-range table differs from flags::FLAG_RANGES; paste this:\n{}",
            markdown_table()
        );
    }
}
