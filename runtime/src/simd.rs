//! Four-wide helpers for the runtime's table reads (SSE through glam's
//! `Vec4`, no `unsafe`): rows of two nodes × 3 channels as two overlapping
//! vectors, the stencil sums and the log decoding. Every lane performs the
//! scalar code's operations in its order, so results are bit-identical to
//! [`skytables_formats::interp::apply`] and to the per-lane batch paths.

use glam::{Vec3, Vec4, Vec4Swizzles};
use skytables_formats::interp::Stencil;

/// A row of two azimuth nodes × 3 floats held as two overlapping SSE
/// vectors (glam): floats 0–3 and 2–5. Floats 2 and 3 sit in both, summed
/// with the same operations, so each lane is the scalar sum's.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Row6 {
    pub lo: Vec4,
    pub hi: Vec4,
}

impl Row6 {
    pub(crate) const ZERO: Row6 = Row6 {
        lo: Vec4::ZERO,
        hi: Vec4::ZERO,
    };

    /// The row's six floats in order.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f32; 6] {
        let (l, h) = (self.lo, self.hi);
        [l.x, l.y, l.z, l.w, h.z, h.w]
    }

    /// `self + w · row`, lane by lane (the scalar `acc += w * x` of each
    /// float).
    #[inline(always)]
    pub(crate) fn add_scaled(&mut self, w: f32, row: Row6) {
        let w = Vec4::splat(w);
        self.lo += w * row.lo;
        self.hi += w * row.hi;
    }

    /// The row at float `at` of `data`, the offset clamped into it (the
    /// callers' offsets are inside; the clamp lets the read go unchecked).
    /// Zeros if `data` holds fewer than six floats.
    #[inline(always)]
    pub(crate) fn clamped(data: &[f32], at: usize) -> Row6 {
        match data.len().checked_sub(6) {
            Some(last) => Row6::clamped_to(data, at, last),
            None => Row6::ZERO,
        }
    }

    /// [`Row6::clamped`] with `last` = `data.len() − 6` computed by the
    /// caller (once for many rows).
    #[inline(always)]
    pub(crate) fn clamped_to(data: &[f32], at: usize, last: usize) -> Row6 {
        let o = at.min(last);
        let row = &data[o..o + 6];
        Row6 {
            lo: Vec4::from_slice(&row[..4]),
            hi: Vec4::from_slice(&row[2..]),
        }
    }
}

/// Lanes 0–2, decoded if the table is log-encoded (four wide).
#[inline(always)]
pub(crate) fn decode4(v: Vec4, log: bool) -> [f32; 3] {
    xyz(decode4v(v, log))
}

/// [`decode4`] kept as a vector (lane 3 is a finite by-product).
#[inline(always)]
pub(crate) fn decode4v(v: Vec4, log: bool) -> Vec4 {
    if log {
        Vec4::from_array(exp_fast4(v.to_array()))
    } else {
        v
    }
}

/// Each lane if finite and positive, else 0 (the scalar
/// `if x.is_finite() && x > 0.0 { x } else { 0.0 }`, four wide).
#[inline(always)]
pub(crate) fn positive_finite(v: Vec4) -> Vec4 {
    Vec4::select(v.is_finite_mask() & v.cmpgt(Vec4::ZERO), v, Vec4::ZERO)
}

/// [`exp_fast`](skytables_formats::real::exp_fast) on four values, written
/// as a loop over an array so that it compiles four wide.
#[inline(always)]
pub(crate) fn exp_fast4(v: [f32; 4]) -> [f32; 4] {
    let mut out = [0f32; 4];
    for l in 0..4 {
        out[l] = skytables_formats::real::exp_fast(v[l]);
    }
    out
}

/// A table's corners over its leading (camera) axes: the offsets (floats)
/// of each corner's first node and the corners' weights, slowest axis
/// the highest bit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Corners<const Q: usize> {
    pub offsets: [usize; Q],
    pub weights: [f32; Q],
}

/// Σ over the corners of weight × the 6 floats at `at` past each corner,
/// from zero in corner order (rows out of the table count as zeros).
#[inline(always)]
pub(crate) fn first_stage<const Q: usize>(data: &[f32], c: &Corners<Q>, at: usize) -> Row6 {
    // Offsets are inside the table (its shape is validated at open); the
    // clamp keeps any read inside `data`.
    let mut acc = Row6::ZERO;
    let Some(last) = data.len().checked_sub(6) else {
        return acc;
    };
    for q in 0..Q {
        acc.add_scaled(
            c.weights[q],
            Row6::clamped_to(data, c.offsets[q] + at, last),
        );
    }
    acc
}

/// The first stage for every node of a corner block of `block` floats,
/// written to `out` (the same sums as [`first_stage`], 3 floats at a time).
pub(crate) fn first_stage_block<const Q: usize>(
    data: &[f32],
    c: &Corners<Q>,
    block: usize,
    out: &mut [f32],
) {
    for (n, o) in out.chunks_exact_mut(3).take(block / 3).enumerate() {
        let mut acc = [0f32; 3];
        for q in 0..Q {
            let at = c.offsets[q] + n * 3;
            if let Some(v) = data.get(at..at + 3) {
                let w = c.weights[q];
                for k in 0..3 {
                    acc[k] += w * v[k];
                }
            }
        }
        o.copy_from_slice(&acc);
    }
}

/// [`skytables_formats::interp::apply_pair`] for 3 channels: the values at
/// the last axis' lower and upper node, channels in lanes 0–2 (zeros if the
/// table is shorter than the stencil reaches; never reads outside).
#[inline(always)]
pub(crate) fn apply3_pair<const R: usize>(st: &Stencil<R>, data: &[f32]) -> (Vec4, Vec4) {
    if data.len() < st.end || st.end < 6 {
        return (Vec4::ZERO, Vec4::ZERO);
    }
    // Every row ends by st.end ≤ data.len(): the clamp is a no-op.
    let last = st.end - 6;
    let mut acc = Row6::ZERO;
    for r in 0..R {
        acc.add_scaled(st.weights[r], Row6::clamped_to(data, st.offsets[r], last));
    }
    // The upper node's channels are floats 3–5: lanes 1–3 of `hi`.
    (acc.lo, acc.hi.yzww())
}

/// [`skytables_formats::interp::apply`] for 3 channels, in lanes 0–2.
#[inline(always)]
pub(crate) fn apply3<const R: usize>(st: &Stencil<R>, data: &[f32]) -> Vec4 {
    let (lo, hi) = apply3_pair(st, data);
    lo + Vec4::splat(st.last) * (hi - lo)
}

/// Lanes 0–2 as an array.
#[inline(always)]
pub(crate) fn xyz(v: Vec4) -> [f32; 3] {
    [v.x, v.y, v.z]
}

/// A constituent's phase function (code as in the phases section, see
/// `query::phase_value`) at four scattering cosines, sr⁻¹: the formulas
/// of [`skytables_formats::phase`] four wide (rounding may differ from
/// the scalar calls' in the last bit).
#[inline(always)]
pub(crate) fn phase4(code: u32, g: f32, nu: Vec4) -> Vec4 {
    const INV_4PI: f32 = (1.0 / (4.0 * core::f64::consts::PI)) as f32;
    let one = Vec4::ONE;
    let denom = Vec4::splat(1.0 + g * g) - nu * (2.0 * g);
    match code {
        1 => (one + nu * nu) * (0.75 * INV_4PI),
        2 => Vec4::splat(INV_4PI * (1.0 - g * g)) / (denom * denom.sqrt()),
        3 => {
            (one + nu * nu) * (1.5 * INV_4PI * (1.0 - g * g) / (2.0 + g * g))
                / (denom * denom.sqrt())
        }
        4 => Vec4::splat(INV_4PI),
        _ => Vec4::ZERO,
    }
}

/// 2^x four wide, relative error below 10⁻⁵ for x in [−126, 127]
/// (clamped outside; NaN gives 2^−126), for values already interpolated
/// (a LUT's): n = round(x) through + 1.5·2²³, the remainder f in
/// [−½, ½] through the degree-5 Taylor polynomial of e^(f ln 2), and 2^n
/// from the exponent bits.
#[inline(always)]
pub(crate) fn exp2_fast4(x: Vec4) -> Vec4 {
    const ROUND: f32 = 12_582_912.0;
    const L1: f32 = core::f32::consts::LN_2;
    const L2: f32 = L1 * L1 / 2.0;
    const L3: f32 = L2 * L1 / 3.0;
    const L4: f32 = L3 * L1 / 4.0;
    const L5: f32 = L4 * L1 / 5.0;
    // max/min with the constant second: NaN becomes −126.
    let x = x.max(Vec4::splat(-126.0)).min(Vec4::splat(127.0));
    let shifted = x + Vec4::splat(ROUND);
    let n = shifted - Vec4::splat(ROUND);
    let f = x - n;
    let p = Vec4::ONE
        + f * (Vec4::splat(L1)
            + f * (Vec4::splat(L2) + f * (Vec4::splat(L3) + f * (Vec4::splat(L4) + f * L5))));
    let bits = shifted.to_array().map(|s| {
        let n = (s.to_bits() as i32).wrapping_sub(0x4b40_0000);
        f32::from_bits((n.wrapping_add(127) as u32) << 23)
    });
    p * Vec4::from_array(bits)
}

/// The lower node of each coordinate `x` in [0, `last`]: ⌊x⌋, at most
/// `last` − 1 and at least 0 (an integer x may give one node lower, with
/// weight 1 on the upper node: the same value). x − ½ rounded to the
/// nearest integer through + 2²³ − 2²³, cheaper than SSE2's ⌊⌋.
#[inline(always)]
pub(crate) fn lower_node(x: Vec4, last: Vec4) -> Vec4 {
    const ROUND: f32 = 8_388_608.0;
    let n = ((x - Vec4::splat(0.5)) + Vec4::splat(ROUND)) - Vec4::splat(ROUND);
    n.min(last - Vec4::ONE).max(Vec4::ZERO)
}

/// Four views from a group of up to four, a short group repeating its
/// first view (an empty one: straight up).
#[inline(always)]
pub(crate) fn padded(group: &[Vec3]) -> [Vec3; 4] {
    match <&[Vec3; 4]>::try_from(group) {
        Ok(whole) => *whole,
        Err(_) => {
            let mut lanes = [group.first().copied().unwrap_or(Vec3::Z); 4];
            for (l, v) in lanes.iter_mut().zip(group) {
                *l = *v;
            }
            lanes
        }
    }
}

/// Four unit directions' (x, y, z lanes) view-relative cosines: μ (with
/// `up`), ν (with the unit `to_sun`) and cos φ between their horizontal
/// projections, from μ_s = `up` · `to_sun` (the scalar `view_coords` and
/// `cos_phi_from`, four wide).
#[inline(always)]
pub(crate) fn view_cosines4(
    (x, y, z): (Vec4, Vec4, Vec4),
    up: Vec3,
    to_sun: Vec3,
    mu_s: f32,
) -> (Vec4, Vec4, Vec4) {
    let one = Vec4::ONE;
    let mu = (x * up.x + y * up.y + z * up.z).clamp(-one, one);
    let nu = (x * to_sun.x + y * to_sun.y + z * to_sun.z).clamp(-one, one);
    let sines2 = (one - mu * mu) * (1.0 - mu_s * mu_s);
    let cos_phi = Vec4::select(
        sines2.cmpgt(Vec4::splat(1e-12)),
        ((nu - mu * mu_s) / sines2.sqrt()).clamp(-one, one),
        one,
    );
    (mu, nu, cos_phi)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    /// The fast 2^x against f64 over its whole range, every 1/64: the
    /// relative error bound the SkyLut's accuracy test relies on.
    #[test]
    fn exp2_fast4_is_within_1e_5() {
        let mut worst = 0f64;
        let mut x = -126.0f32;
        while x < 127.0 {
            let v = Vec4::new(x, x + 1.0 / 256.0, x + 2.0 / 256.0, x + 3.0 / 256.0);
            for (got, x) in exp2_fast4(v).to_array().iter().zip(v.to_array()) {
                let want = (x as f64).exp2();
                worst = worst.max(((*got as f64) - want).abs() / want);
            }
            x += 1.0 / 64.0;
        }
        assert!(worst < 1e-5, "{worst}");
        // Clamped outside, NaN to the low end: finite.
        let edge = exp2_fast4(Vec4::new(f32::NAN, -1e9, 1e9, f32::INFINITY)).to_array();
        assert!(edge.iter().all(|e| e.is_finite() && *e > 0.0), "{edge:?}");
    }

    /// The four-wide phase functions against the scalar ones.
    #[test]
    fn phase4_matches_the_scalar_phases() {
        for code in 1..=5u32 {
            for g in [0.0f32, 0.5, 0.8, -0.3] {
                for nu in [-1.0f32, -0.4, 0.0, 0.7, 0.999, 1.0] {
                    let want = crate::coords::phase_value(code, g, nu);
                    let got = phase4(code, g, Vec4::splat(nu)).x;
                    assert!(
                        (got - want).abs() <= 1e-6 * want.abs() + 1e-12,
                        "code {code} g {g} nu {nu}: {got} against {want}"
                    );
                }
            }
        }
    }
}
