//! The late scattering orders summed by a Krylov extrapolation.
//!
//! From order 3 on the field's orders follow one linear map K (the late
//! lines' march, then the line kernels F̄ of eq. (6), and the Lambert
//! ground): x_{n+1} = K x_n, x_n the state an order's march reads (its
//! source S′ and the ground irradiance it reflects). Summed as the series
//! Σ x_n they converge as the largest eigenvalue of K, about 0.7 for an
//! aerosol optical depth of 2: 16 orders for the last 1 %. The sum
//! T = Σ_{n≥3} x_n solves (I − K) T = x_3, and after m orders the states
//! span a Krylov space of K in which GMRES finds the T that leaves the
//! least residual: T ≈ Σ_{i<m} c_i x_{3+i}, c the least-squares solution
//! of x_3 ≈ Σ c_i (x_{3+i} − x_{4+i}) (the differences are (I − K) x_{3+i}).
//! What the orders marched so far leave out is R = Σ_{i<m} (c_i − 1)
//! x_{3+i}, a combination of states already marched, so its light is
//! known before it is marched (each quantity the field accumulates is
//! linear in the state); one more march turns it into all of them.
//! (T′ = x_3 + Σ c_i x_{4+i}, one more application of K, needs the light
//! of the state not yet marched, which its guess made a poorer stopping
//! rule.)
//!
//! The series stops on R once two successive fits agree on the total
//! light to the tolerance: for τ 2 after 10 orders instead of 16 and a
//! geometric tail (docs/performance.md "Session 28").
//!
//! The inner product weighs each field node by the inverse square of its
//! own first late source (floored at a small share of the brightest
//! node's), so every node's relative residual counts alike: the fit is not
//! left to the bright nodes near the ground alone.

/// The largest share of the total (per CIE channel) that the remainder may
/// carry when the series stops on it: two fits may agree early by chance
/// while the Krylov space is small, and a remainder this small bounds what
/// such a fit can cost (were it a fifth off, 1 % of the light). τ 2 stops
/// on fits that agree, at 4.9 % (docs/performance.md "Session 28").
pub const REMAINDER_SHARE_MAX: f64 = 0.05;

/// A node's weight floor, as a share of the brightest node's first late
/// source: darker nodes (deep twilight, 1e-10 of the day) weigh as this.
const NODE_WEIGHT_FLOOR: f64 = 1e-3;

/// The late orders' states and what their marches gave.
pub(crate) struct LateSeries {
    /// Floats per node in a source (`[node][…]`).
    per_node: usize,
    /// Each late order's source S′ (f32, as the field keeps it), oldest
    /// first, then the newest source not yet marched.
    sources: Vec<Vec<f32>>,
    /// The ground irradiance each state's march reflects, `[sun][w]`.
    grounds: Vec<Vec<Vec<f64>>>,
    /// Each marched late order's light per wavelength (its line radiances
    /// summed over nodes and lines).
    light: Vec<Vec<f64>>,
    /// Per-node weight of the inner product.
    weights: Vec<f64>,
    /// Inner products ⟨u_i, u_j⟩ of the differences u_i = x_i − x_{i+1}.
    gram: Vec<Vec<f64>>,
    /// ⟨u_i, x_0⟩.
    rhs: Vec<f64>,
    /// The previous fit's predicted total light per wavelength.
    predicted: Option<Vec<f64>>,
}

/// The remainder the series stops on: the state to march once more.
pub(crate) struct Remainder {
    /// Its source S′, laid out as the field's.
    pub source: Vec<f32>,
    /// The ground irradiance its march reflects, `[sun][w]`.
    pub ground: Vec<Vec<f64>>,
}

/// What a fit predicts after a late order.
pub(crate) struct Prediction {
    /// The remainder's light per wavelength (predicted).
    pub remaining: Vec<f64>,
    /// How far this fit's total light moved from the previous fit's, per
    /// wavelength (infinite for the first fit).
    pub moved: Vec<f64>,
    /// The combination of the states that makes the remainder, oldest
    /// state first.
    coefficients: Vec<f64>,
}

impl LateSeries {
    /// An empty series whose sources hold `per_node` floats per field
    /// node.
    pub fn new(per_node: usize) -> Self {
        LateSeries {
            per_node,
            sources: Vec::new(),
            grounds: Vec::new(),
            light: Vec::new(),
            weights: Vec::new(),
            gram: Vec::new(),
            rhs: Vec::new(),
            predicted: None,
        }
    }

    /// Adds the state the next late order marches: its source and the
    /// ground irradiance it reflects.
    pub fn push_state(&mut self, source: &[f32], ground: &[Vec<f64>]) {
        if self.sources.is_empty() {
            self.weights = node_weights(source, self.per_node);
        }
        self.sources.push(source.to_vec());
        self.grounds.push(ground.to_vec());
        let n = self.sources.len();
        if n >= 2 {
            // The new difference u_{n-2} = x_{n-2} − x_{n-1}.
            let new = n - 2;
            let dots: Vec<f64> = (0..=new).map(|i| self.dot_differences(i, new)).collect();
            for (i, d) in dots.iter().enumerate().take(new) {
                self.gram[i].push(*d);
            }
            self.gram.push(dots);
            let r = self.weighted_dot(|q| {
                (self.sources[new][q] as f64 - self.sources[new + 1][q] as f64)
                    * self.sources[0][q] as f64
            });
            self.rhs.push(r);
        }
    }

    /// Adds the light per wavelength of the late order just marched (the
    /// state pushed before it).
    pub fn push_light(&mut self, light: Vec<f64>) {
        self.light.push(light);
    }

    /// Fits the remainder after the orders marched (at least two, and the
    /// state after the last pushed) and predicts its light; `running`: the
    /// light of every order so far, per wavelength.
    fn predict(&mut self, running: &[f64]) -> Option<Prediction> {
        let m = self.light.len();
        if m < 2 || self.sources.len() != m + 1 {
            return None;
        }
        let c = solve_least_squares(&self.gram, &self.rhs)?;
        // R = Σ_{i<m} (c_i − 1) x_i: every state in it is marched, so its
        // light is known.
        let mut coefficients: Vec<f64> = c.iter().map(|c| c - 1.0).collect();
        coefficients.push(0.0);
        let nw = running.len();
        let remaining: Vec<f64> = (0..nw)
            .map(|w| (0..m).map(|j| coefficients[j] * self.light[j][w]).sum())
            .collect();
        let total: Vec<f64> = running.iter().zip(&remaining).map(|(a, b)| a + b).collect();
        let moved = match &self.predicted {
            Some(p) => p.iter().zip(&total).map(|(a, b)| (a - b).abs()).collect(),
            None => vec![f64::INFINITY; nw],
        };
        self.predicted = Some(total);
        Some(Prediction {
            remaining,
            moved,
            coefficients,
        })
    }

    /// The remainder to march once more, and its predicted share of the
    /// total (`share`: of light per wavelength, as a share of the total so
    /// far in the CIE channel where it is largest), once this fit and the
    /// one before agree on the total light to `tolerance` and the remainder
    /// is at most `share_max` (the field's: [`REMAINDER_SHARE_MAX`]);
    /// `running`: the light of every order so far, per wavelength.
    pub fn remainder_if_converged(
        &mut self,
        running: &[f64],
        share: impl Fn(&[f64]) -> f64,
        (tolerance, share_max): (f64, f64),
    ) -> Option<(Remainder, f64)> {
        let p = self.predict(running)?;
        let remaining = share(&p.remaining);
        let converged = share(&p.moved) < tolerance && remaining <= share_max;
        converged.then(|| (self.remainder(&p), remaining))
    }

    /// The remainder state of `prediction`.
    fn remainder(&self, prediction: &Prediction) -> Remainder {
        let len = self.sources[0].len();
        let mut source = vec![0f32; len];
        for (c, x) in prediction.coefficients.iter().zip(&self.sources) {
            if *c == 0.0 {
                continue;
            }
            for (o, v) in source.iter_mut().zip(x) {
                *o += (*c * *v as f64) as f32;
            }
        }
        let mut ground = vec![vec![0.0; self.grounds[0][0].len()]; self.grounds[0].len()];
        for (c, g) in prediction.coefficients.iter().zip(&self.grounds) {
            for (o, v) in ground.iter_mut().zip(g) {
                for (o, v) in o.iter_mut().zip(v) {
                    *o += c * v;
                }
            }
        }
        Remainder { source, ground }
    }

    fn dot_differences(&self, i: usize, j: usize) -> f64 {
        let (a0, a1) = (&self.sources[i], &self.sources[i + 1]);
        let (b0, b1) = (&self.sources[j], &self.sources[j + 1]);
        self.weighted_dot(|q| (a0[q] as f64 - a1[q] as f64) * (b0[q] as f64 - b1[q] as f64))
    }

    /// Σ over nodes of the node's weight times Σ of `f` over its floats.
    fn weighted_dot(&self, f: impl Fn(usize) -> f64) -> f64 {
        self.weights
            .iter()
            .enumerate()
            .map(|(node, w)| {
                let at = node * self.per_node;
                w * (at..at + self.per_node).map(&f).sum::<f64>()
            })
            .sum()
    }
}

/// Each node's weight: the inverse square of its source's sum, floored at
/// [`NODE_WEIGHT_FLOOR`] of the brightest node's.
fn node_weights(source: &[f32], per_node: usize) -> Vec<f64> {
    let sums: Vec<f64> = source
        .chunks(per_node)
        .map(|n| n.iter().map(|&v| v.max(0.0) as f64).sum())
        .collect();
    let floor = NODE_WEIGHT_FLOOR * sums.iter().fold(0.0f64, |a, &b| a.max(b));
    sums.iter()
        .map(|&s| {
            let s = s.max(floor);
            if s > 0.0 { 1.0 / (s * s) } else { 0.0 }
        })
        .collect()
}

/// A difference whose part orthogonal to the differences before it is
/// below this share of its own norm adds no direction: the f32 states
/// carry about 1e-7 of noise, and a late state is nearly the one before it
/// times the largest eigenvalue, so its difference is nearly parallel.
const INDEPENDENT_SHARE_MIN: f64 = 1e-4;

/// The least-squares coefficients from the normal equations `gram` c =
/// `rhs` (symmetric positive semi-definite) by a Cholesky factorisation
/// that drops each column whose part independent of the columns kept
/// before it is below [`INDEPENDENT_SHARE_MIN`] of its norm (its
/// coefficient 0); `None` when no column is kept.
fn solve_least_squares(gram: &[Vec<f64>], rhs: &[f64]) -> Option<Vec<f64>> {
    let n = rhs.len();
    let mut kept: Vec<usize> = Vec::new();
    // Rows of L over the kept columns.
    let mut l: Vec<Vec<f64>> = Vec::new();
    for i in 0..n {
        let row: Vec<f64> = kept.iter().map(|&j| gram[i][j]).collect();
        // Forward substitution for the new row against the kept block.
        let mut li = vec![0.0; kept.len()];
        for a in 0..kept.len() {
            li[a] = (row[a] - (0..a).map(|q| l[a][q] * li[q]).sum::<f64>()) / l[a][a];
        }
        let d = gram[i][i] - li.iter().map(|v| v * v).sum::<f64>();
        if gram[i][i] > 0.0 && d > INDEPENDENT_SHARE_MIN * INDEPENDENT_SHARE_MIN * gram[i][i] {
            li.push(d.sqrt());
            l.push(li);
            kept.push(i);
        }
    }
    if kept.is_empty() {
        return None;
    }
    let k = kept.len();
    let mut y = vec![0.0; k];
    for a in 0..k {
        y[a] = (rhs[kept[a]] - (0..a).map(|q| l[a][q] * y[q]).sum::<f64>()) / l[a][a];
    }
    let mut c_kept = vec![0.0; k];
    for a in (0..k).rev() {
        c_kept[a] = (y[a] - (a + 1..k).map(|q| l[q][a] * c_kept[q]).sum::<f64>()) / l[a][a];
    }
    let mut c = vec![0.0; n];
    for (a, &i) in kept.iter().enumerate() {
        c[i] = c_kept[a];
    }
    Some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear map on `n` nodes of `per_node` values: a symmetric
    /// matrix with eigenvalues `eigen` (an orthogonal basis from a fixed
    /// Householder reflection, repeated), applied as x ↦ K x.
    struct Map {
        k: Vec<Vec<f64>>,
    }

    impl Map {
        fn new(eigen: &[f64], dim: usize) -> Self {
            // Householder reflection H = I − 2 v vᵀ/‖v‖², v fixed.
            let v: Vec<f64> = (0..dim).map(|i| 1.0 + ((i * 7) % 5) as f64).collect();
            let vv: f64 = v.iter().map(|a| a * a).sum();
            let h = |i: usize, j: usize| (i == j) as u8 as f64 - 2.0 * v[i] * v[j] / vv;
            let lambda = |i: usize| eigen[i % eigen.len()];
            let k = (0..dim)
                .map(|i| {
                    (0..dim)
                        .map(|j| (0..dim).map(|q| h(i, q) * lambda(q) * h(q, j)).sum())
                        .collect()
                })
                .collect();
            Map { k }
        }

        fn apply(&self, x: &[f64]) -> Vec<f64> {
            self.k
                .iter()
                .map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum())
                .collect()
        }
    }

    /// Runs the series x_{n+1} = K x_n from `x0`, fitting after each term,
    /// until the remainder converges; returns the terms marched and the
    /// remainder's light against the true remainder's (light = the sum of
    /// the state, one wavelength).
    fn run(map: &Map, x0: Vec<f64>, per_node: usize, tolerance: f64) -> (usize, f64, f64) {
        let f32s = |x: &[f64]| x.iter().map(|&v| v as f32).collect::<Vec<f32>>();
        let light = |x: &[f64]| vec![x.iter().sum::<f64>()];
        let ground = vec![vec![0.0]];
        let mut series = LateSeries::new(per_node);
        let mut x = x0.clone();
        let mut running = 0.0;
        series.push_state(&f32s(&x), &ground);
        for marched in 1..=60 {
            running += light(&x)[0];
            series.push_light(light(&x));
            x = map.apply(&x);
            series.push_state(&f32s(&x), &ground);
            let share = |v: &[f64]| v[0] / running;
            if let Some((rest, _)) =
                series.remainder_if_converged(&[running], share, (tolerance, f64::INFINITY))
            {
                // The true remainder: Σ_{n ≥ marched} K^n x0.
                let mut truth = 0.0;
                let mut y = x.clone();
                for _ in 0..2000 {
                    truth += light(&y)[0];
                    y = map.apply(&y);
                }
                let got: f64 = rest.source.iter().map(|&v| v as f64).sum();
                return (marched, got, truth);
            }
        }
        panic!("the fits never agreed");
    }

    /// One mode: the first fit is exact (r/(1 − r) of the last term), and
    /// the second confirms it.
    #[test]
    fn one_geometric_mode_is_summed_exactly() {
        let map = Map::new(&[0.8], 12);
        let x0: Vec<f64> = (0..12).map(|i| 1.0 + i as f64).collect();
        let (marched, got, truth) = run(&map, x0, 3, 1e-4);
        assert!(marched <= 3, "{marched} terms for one mode");
        assert!((got / truth - 1.0).abs() < 1e-5, "{got} against {truth}");
    }

    /// Three modes (0.9, 0.6, 0.2: the slowest as slow as 50 orders for
    /// the last 1 %): the remainder converges in a few terms, as the
    /// Krylov space holds every mode, and to the tolerance asked.
    #[test]
    fn a_few_modes_are_summed_in_as_many_terms() {
        let map = Map::new(&[0.9, 0.6, 0.2], 24);
        let x0: Vec<f64> = (0..24).map(|i| 1.0 + ((i * 5) % 7) as f64).collect();
        let (marched, got, truth) = run(&map, x0.clone(), 4, 1e-4);
        assert!(marched <= 6, "{marched} terms for three modes");
        let total: f64 = truth
            + (0..marched)
                .fold((0.0, x0), |(s, x), _| {
                    (s + x.iter().sum::<f64>(), map.apply(&x))
                })
                .0;
        assert!(
            (got - truth).abs() < 1e-4 * total,
            "remainder {got} against {truth} of a total {total}"
        );
    }

    /// The normal equations: an exact system is solved, a dependent column
    /// dropped, an empty one refused.
    #[test]
    fn least_squares_solve_drop_and_refuse() {
        let gram = vec![vec![4.0, 2.0], vec![2.0, 3.0]];
        let c = solve_least_squares(&gram, &[6.0, 5.0]).unwrap();
        assert!(
            (c[0] - 1.0).abs() < 1e-9 && (c[1] - 1.0).abs() < 1e-9,
            "{c:?}"
        );
        // Columns u and 2u: the second adds nothing.
        let gram = vec![vec![1.0, 2.0], vec![2.0, 4.0]];
        let c = solve_least_squares(&gram, &[3.0, 6.0]).unwrap();
        assert!((c[0] - 3.0).abs() < 1e-9 && c[1] == 0.0, "{c:?}");
        assert!(solve_least_squares(&[vec![0.0]], &[1.0]).is_none());
    }
}
