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
        // x is finite and in [lo, hi] (≥ 0, far below 2^31): truncation is
        // floor, and the signed conversion (one instruction) is the
        // unsigned one.
        let mut i = x as i32 as u32;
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

/// A precomputed multilinear stencil over `N` axes: the `R = 2^(N−1)`
/// rows of two adjacent nodes along the last (fastest) axis, with their
/// weights. Built once per query and applied to every table of the same
/// shape, it replaces [`lookup`]'s per-corner index arithmetic (the same
/// result up to float rounding).
#[derive(Debug, Clone, Copy)]
pub struct Stencil<const R: usize> {
    /// Offset (in floats) of each row's first node.
    pub offsets: [usize; R],
    /// Weight of each row.
    pub weights: [f32; R],
    /// Weight of the upper node along the last axis.
    pub last: f32,
    /// One past the highest float any row reads.
    pub end: usize,
}

/// Builds the stencil for a table of `counts` nodes (slowest first) and
/// `channels` floats per node at `coords`. `R` must be `2^(N−1)`.
#[inline]
pub fn stencil<const N: usize, const R: usize>(
    counts: &[u32; N],
    coords: &[AxisCoord; N],
    channels: usize,
) -> Stencil<R> {
    // A compile-time check: a wrong R is a build error, never a panic.
    const { assert!(N >= 1 && R == 1 << (N - 1)) };
    let mut stride = [0usize; N];
    let mut s = channels;
    for a in (0..N).rev() {
        stride[a] = s;
        // Table sizes are validated at open (far below usize::MAX).
        s = s.wrapping_mul(counts[a] as usize);
    }
    let mut base = 0usize;
    let mut frac = [0f32; N];
    for a in 0..N {
        let (i, f) = coords[a].split();
        base += i as usize * stride[a];
        frac[a] = f;
    }
    let mut st = Stencil {
        offsets: [base; R],
        weights: [1.0; R],
        last: frac[N - 1],
        end: 0,
    };
    // Row bit for axis a: the slowest axis is the highest bit. Built by
    // doubling, slowest axis first, without branches: after axis a the
    // first 2^(a+1) rows hold every combination of the axes so far, each
    // weight the product of its axes' weights in axis order (from 1, so the
    // same bits as multiplying them in one by one).
    let mut rows = 1;
    for a in 0..N - 1 {
        let (f, g) = (frac[a], 1.0 - frac[a]);
        for r in (0..rows).rev() {
            let (o, w) = (st.offsets[r], st.weights[r]);
            st.offsets[2 * r] = o;
            st.weights[2 * r] = w * g;
            st.offsets[2 * r + 1] = o + stride[a];
            st.weights[2 * r + 1] = w * f;
        }
        rows *= 2;
    }
    // The last row (every axis at its upper node) reaches furthest.
    st.end = st.offsets[R - 1] + 2 * channels;
    st
}

/// Applies a stencil to one table with `C` channels per node (zeros if
/// the table is shorter than the stencil reaches; never reads outside).
#[inline]
pub fn apply<const C: usize, const R: usize>(st: &Stencil<R>, data: &[f32]) -> [f32; C] {
    let (lo, hi) = apply_pair::<C, R>(st, data);
    let f = st.last;
    core::array::from_fn(|c| lo[c] + f * (hi[c] - lo[c]))
}

/// [`apply`] without the last axis' lerp: the values at its lower and
/// upper node (zeros if the table is shorter than the stencil reaches).
#[inline]
pub fn apply_pair<const C: usize, const R: usize>(
    st: &Stencil<R>,
    data: &[f32],
) -> ([f32; C], [f32; C]) {
    let mut lo = [0f32; C];
    let mut hi = [0f32; C];
    if data.len() < st.end {
        return (lo, hi);
    }
    for r in 0..R {
        let w = st.weights[r];
        let o = st.offsets[r];
        if let Some(row) = data.get(o..o + 2 * C) {
            for c in 0..C {
                lo[c] += w * row[c];
                hi[c] += w * row[C + c];
            }
        }
    }
    (lo, hi)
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
    fn stencil_equals_lookup() {
        // A 4-D table of pseudo-random values, 3 channels.
        let counts = [3u32, 4, 6, 5];
        let n: usize = counts.iter().map(|&c| c as usize).product::<usize>() * 3;
        let mut state = 12345u32;
        let data: [f32; 1080] = core::array::from_fn(|_| {
            state = state.wrapping_mul(1664525).wrapping_add(1013904223);
            (state >> 8) as f32 / (1 << 24) as f32
        });
        assert_eq!(n, data.len());
        for k in 0..200 {
            let t = k as f32 * 0.618;
            let coords = [
                AxisCoord::full((t * 1.3) % 2.5, 3),
                AxisCoord::full((t * 0.7) % 3.9, 4),
                AxisCoord {
                    x: (t * 2.1) % 6.0,
                    lo: 3,
                    hi: 5,
                },
                AxisCoord::full((t * 3.3) % 4.0 - 0.2, 5),
            ];
            let a = lookup::<4, 3>(&data, &counts, &coords);
            let st = stencil::<4, 8>(&counts, &coords, 3);
            let b = apply::<3, 8>(&st, &data);
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() < 1e-5, "{a:?} {b:?}");
            }
        }
        // Short data reads nothing.
        let st = stencil::<4, 8>(&counts, &[AxisCoord::full(9.0, 3); 4], 3);
        assert_eq!(apply::<3, 8>(&st, &data[..10]), [0.0; 3]);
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
