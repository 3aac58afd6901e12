//! Phase functions: normalisation over the sphere and samplers against
//! their densities (χ² goodness of fit, fixed seeds).

use skytables_bake::physics::optics::gauss_legendre_8;
use skytables_bake::physics::phase::Phase;
use skytables_bake::solvers::rng::Rng;

fn phases() -> Vec<Phase> {
    vec![
        Phase::Rayleigh,
        Phase::Isotropic,
        Phase::HenyeyGreenstein { g: 0.0 },
        Phase::HenyeyGreenstein { g: 0.8 },
        Phase::HenyeyGreenstein { g: -0.5 },
        Phase::HenyeyGreenstein { g: 0.99 },
        Phase::CornetteShanks { g: 0.8 },
        Phase::CornetteShanks { g: 0.99 },
        Phase::CornetteShanks { g: -0.3 },
    ]
}

/// ∫ 2π p(μ) dμ over [a, b] by composite 8-point Gauss–Legendre on a grid
/// graded toward the forward peak (μ → 1), where the peaked functions live.
fn integrate(p: &Phase, a: f64, b: f64) -> f64 {
    let gl = |lo: f64, hi: f64| gauss_legendre_8(|mu| p.eval(mu), lo, hi);
    // Cells: uniform in log(1 − μ) near 1, uniform elsewhere.
    let mut edges = vec![a];
    let n = 4000;
    for i in 1..n {
        let f = i as f64 / n as f64;
        // map f ∈ (0,1) to μ with dense spacing near b when b = 1
        let mu = b - (b - a) * (1.0 - f).powi(6);
        edges.push(mu);
    }
    edges.push(b);
    2.0 * std::f64::consts::PI * edges.windows(2).map(|w| gl(w[0], w[1])).sum::<f64>()
}

#[test]
fn every_phase_function_integrates_to_one() {
    for p in phases() {
        let total = integrate(&p, -1.0, 1.0);
        assert!((total - 1.0).abs() < 1e-4, "{p:?}: ∫ = {total}");
    }
    assert_eq!(Phase::None.eval(0.3), 0.0);
}

/// Chi-square critical value for `dof` degrees of freedom at significance
/// 0.001 (Wilson–Hilferty approximation, accurate to < 1 % for dof ≥ 10).
fn chi2_critical_0001(dof: usize) -> f64 {
    let k = dof as f64;
    let z = 3.090_232; // standard normal quantile at 0.999
    k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
}

#[test]
fn samplers_match_their_densities() {
    let n = 400_000usize;
    let bins = 80usize;
    for (index, p) in phases().into_iter().enumerate() {
        let mut rng = Rng::new(42, index as u64, 0);
        let mut counts = vec![0usize; bins];
        // Bins uniform in t = (1 − μ)^(1/3), which resolves the forward peak.
        let to_bin = |mu: f64| {
            let t = ((1.0 - mu).max(0.0) / 2.0).cbrt();
            ((t * bins as f64) as usize).min(bins - 1)
        };
        for _ in 0..n {
            let u = rng.uniform();
            let mu = p.sample_cos(u, || rng.uniform());
            assert!((-1.0..=1.0).contains(&mu), "{p:?}: sample {mu}");
            counts[to_bin(mu)] += 1;
        }
        // Expected counts per bin from the density, merging bins under 20.
        let edge = |i: usize| 1.0 - 2.0 * (i as f64 / bins as f64).powi(3);
        let mut chi2 = 0.0;
        let mut dof = 0usize;
        let (mut obs_acc, mut exp_acc) = (0.0, 0.0);
        for i in 0..bins {
            let (hi, lo) = (edge(i), edge(i + 1));
            exp_acc += n as f64 * integrate(&p, lo, hi);
            obs_acc += counts[i] as f64;
            if exp_acc >= 20.0 || i == bins - 1 {
                chi2 += (obs_acc - exp_acc) * (obs_acc - exp_acc) / exp_acc;
                dof += 1;
                obs_acc = 0.0;
                exp_acc = 0.0;
            }
        }
        let dof = dof - 1;
        let crit = chi2_critical_0001(dof);
        assert!(
            chi2 < crit,
            "{p:?}: χ² = {chi2:.1} with {dof} dof (critical {crit:.1})"
        );
    }
}

#[test]
fn chi_square_test_detects_a_wrong_sampler() {
    // The test has power: HG(0.8) samples judged against HG(0.7) fail.
    let n = 400_000usize;
    let bins = 80usize;
    let sampler = Phase::HenyeyGreenstein { g: 0.8 };
    let model = Phase::HenyeyGreenstein { g: 0.7 };
    let mut rng = Rng::new(1, 0, 0);
    let mut counts = vec![0usize; bins];
    for _ in 0..n {
        let mu = sampler.sample_cos(rng.uniform(), || 0.0);
        let t = ((1.0 - mu).max(0.0) / 2.0).cbrt();
        counts[((t * bins as f64) as usize).min(bins - 1)] += 1;
    }
    let edge = |i: usize| 1.0 - 2.0 * (i as f64 / bins as f64).powi(3);
    let chi2: f64 = (0..bins)
        .map(|i| {
            let e = n as f64 * integrate(&model, edge(i + 1), edge(i));
            (counts[i] as f64 - e).powi(2) / e
        })
        .sum();
    assert!(chi2 > 10.0 * chi2_critical_0001(bins - 1), "χ² = {chi2}");
}
