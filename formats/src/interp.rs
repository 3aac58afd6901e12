//! Multilinear interpolation over row-major tables (axes slowest first,
//! channels innermost), as the runtime does it. Node coordinates are
//! continuous indices; each axis may restrict interpolation to a node range
//! (the horizon-split halves), outside which coordinates clamp.

/// One axis of a lookup: continuous node coordinate and the inclusive node
/// range to stay within.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisCoord {
    /// Continuous node coordinate.
    pub x: f32,
    /// First node usable.
    pub lo: u32,
    /// Last node usable (≥ lo).
    pub hi: u32,
}

impl AxisCoord {
    /// A coordinate over the whole axis of `count` nodes.
    #[inline]
    pub fn full(x: f32, count: u32) -> Self {
        AxisCoord {
            x,
            lo: 0,
            hi: count.saturating_sub(1),
        }
    }

    /// Lower node index and weight of the upper node, within [lo, hi].
    #[inline]
    pub fn split(&self) -> (u32, f32) {
        let lo = self.lo as f32;
        let hi = self.hi as f32;
        let mut x = self.x;
        if !(x > lo) {
            x = lo;
        }
        if x > hi {
            x = hi;
        }
        if self.hi == self.lo {
            return (self.lo, 0.0);
        }
        let mut i = x as u32; // x ≥ 0, so truncation is floor
        if i >= self.hi {
            i = self.hi - 1;
        }
        (i, x - i as f32)
    }
}

/// Interpolates `C` channels of a table with `N` axes (sizes `counts`,
/// slowest first) at `coords` into `out`. Returns zeros if `data` is too
/// short for the stated sizes (never reads outside `data`).
pub fn lookup<const N: usize, const C: usize>(
    data: &[f32],
    counts: &[u32; N],
    coords: &[AxisCoord; N],
) -> [f32; C] {
    let mut base = [0u32; N];
    let mut frac = [0f32; N];
    let mut stride = [0usize; N];
    let mut s = C;
    for a in (0..N).rev() {
        stride[a] = s;
        s = s.saturating_mul(counts[a] as usize);
        let (i, f) = coords[a].split();
        base[a] = i;
        frac[a] = f;
    }
    let mut out = [0f32; C];
    if data.len() < s {
        return out;
    }
    for corner in 0..(1usize << N) {
        let mut w = 1.0f32;
        let mut offset = 0usize;
        let mut skip = false;
        for a in 0..N {
            let up = (corner >> a) & 1 == 1;
            let f = frac[a];
            if up {
                if f == 0.0 {
                    skip = true;
                    break;
                }
                w *= f;
                offset += (base[a] as usize + 1) * stride[a];
            } else {
                w *= 1.0 - f;
                offset += base[a] as usize * stride[a];
            }
        }
        if skip || w == 0.0 {
            continue;
        }
        if let Some(v) = data.get(offset..offset + C) {
            for c in 0..C {
                out[c] += w * v[c];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_reproduces_a_plane() {
        // f(i, j) = 2i + 3j, 4×5 nodes, 1 channel.
        let mut data = [0f32; 20];
        for i in 0..4 {
            for j in 0..5 {
                data[i * 5 + j] = (2 * i + 3 * j) as f32;
            }
        }
        let v = lookup::<2, 1>(
            &data,
            &[4, 5],
            &[AxisCoord::full(1.25, 4), AxisCoord::full(3.5, 5)],
        );
        assert!((v[0] - (2.5 + 10.5)).abs() < 1e-5);
        // Clamped at the far corner, exact at nodes.
        let v = lookup::<2, 1>(
            &data,
            &[4, 5],
            &[AxisCoord::full(9.0, 4), AxisCoord::full(4.0, 5)],
        );
        assert_eq!(v[0], 18.0);
    }

    #[test]
    fn restricted_range_does_not_blend_across() {
        let data = [1.0f32, 1.0, 100.0, 100.0];
        let c = AxisCoord {
            x: 1.7,
            lo: 0,
            hi: 1,
        };
        assert_eq!(lookup::<1, 1>(&data, &[4], &[c])[0], 1.0);
    }

    #[test]
    fn short_data_gives_zeros() {
        let data = [1.0f32; 3];
        assert_eq!(
            lookup::<1, 2>(&data, &[4], &[AxisCoord::full(0.0, 4)]),
            [0.0, 0.0]
        );
    }
}
