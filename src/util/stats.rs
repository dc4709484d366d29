//! Two-sample statistics for comparing blocks of runs: Welch's confidence interval for the
//! difference of means, the Mann–Whitney U test (normal approximation with tie and continuity
//! corrections, as SciPy's `method="asymptotic"`), its rank-biserial effect size, and the
//! Hodges–Lehmann shift. Distribution functions come from `statrs`.

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// The comparison of two samples `a` and `b`.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub n_a: usize,
    pub n_b: usize,
    pub mean_a: f64,
    pub mean_b: f64,
    pub median_a: f64,
    pub median_b: f64,
    /// mean(a) − mean(b) and its 95% Welch confidence interval.
    pub diff: f64,
    pub ci95: (f64, f64),
    /// Welch's t-test, two-sided.
    pub welch_t: f64,
    pub welch_p: f64,
    /// Mann–Whitney U of `a` (number of pairs with a > b, ties counting one half).
    pub u: f64,
    pub z: f64,
    /// Two-sided p-value of the Mann–Whitney test.
    pub p: f64,
    /// Rank-biserial correlation `2U/(n_a n_b) − 1`: +1 when every a exceeds every b.
    pub rank_biserial: f64,
    /// Probability that a run of `a` beats a run of `b` (ties half): `U/(n_a n_b)`.
    pub prob_superiority: f64,
    /// Hodges–Lehmann estimate of the shift a − b (median of pairwise differences).
    pub hodges_lehmann: f64,
}

/// The median (NaN for no values); sorts `v`.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Mean and sample variance (the variance is NaN for fewer than two values).
fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, var)
}

/// Mean and sample standard deviation; (NaN, NaN) for no values, a deviation of 0 for one.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    match v.len() {
        0 => (f64::NAN, f64::NAN),
        1 => (v[0], 0.0),
        _ => {
            let (m, var) = mean_var(v);
            (m, var.sqrt())
        }
    }
}

/// Welch's t-test: (t, two-sided p, half-width of the 95% confidence interval of the
/// difference of means).
fn welch(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (ma, va) = mean_var(a);
    let (mb, vb) = mean_var(b);
    let se2 = va / na + vb / nb;
    let se = se2.sqrt();
    let df = se2 * se2 / ((va / na).powi(2) / (na - 1.0) + (vb / nb).powi(2) / (nb - 1.0));
    if se > 0.0 && df.is_finite() {
        let t = StudentsT::new(0.0, 1.0, df).expect("df > 0");
        let tt = (ma - mb) / se;
        (tt, 2.0 * (1.0 - t.cdf(tt.abs())), t.inverse_cdf(0.975) * se)
    } else {
        (f64::NAN, f64::NAN, 0.0)
    }
}

/// The Mann–Whitney test: (U of `a`, z, two-sided p), from the ranks of the pooled sample
/// (average ranks for ties).
fn mann_whitney(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let mut pooled: Vec<(f64, bool)> = a
        .iter()
        .map(|&x| (x, true))
        .chain(b.iter().map(|&x| (x, false)))
        .collect();
    pooled.sort_by(|x, y| x.0.total_cmp(&y.0));
    let n = pooled.len();
    let mut rank_sum_a = 0.0;
    let mut tie_term = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && pooled[j + 1].0 == pooled[i].0 {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        let t = (j - i + 1) as f64;
        tie_term += t * t * t - t;
        for p in &pooled[i..=j] {
            if p.1 {
                rank_sum_a += avg;
            }
        }
        i = j + 1;
    }
    let u = rank_sum_a - na * (na + 1.0) / 2.0;
    let mu = na * nb / 2.0;
    let nn = na + nb;
    let sigma = (na * nb / 12.0 * ((nn + 1.0) - tie_term / (nn * (nn - 1.0)))).sqrt();
    if sigma > 0.0 {
        // Continuity correction towards the mean, as SciPy does: z = (|U − μ| − ½)/σ.
        let d = u - mu;
        let za = (d.abs() - 0.5) / sigma;
        let normal = Normal::new(0.0, 1.0).expect("standard normal");
        let z = if d < 0.0 { -za.max(0.0) } else { za.max(0.0) };
        (u, z, (2.0 * (1.0 - normal.cdf(za))).min(1.0))
    } else {
        (u, 0.0, 1.0)
    }
}

/// Compares two samples (each needs at least two values).
pub fn compare(a: &[f64], b: &[f64]) -> Comparison {
    assert!(
        a.len() >= 2 && b.len() >= 2,
        "each sample needs at least two values"
    );
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (ma, _) = mean_var(a);
    let (mb, _) = mean_var(b);
    let (welch_t, welch_p, half) = welch(a, b);
    let (u, z, p) = mann_whitney(a, b);
    let mut diffs: Vec<f64> = a
        .iter()
        .flat_map(|&x| b.iter().map(move |&y| x - y))
        .collect();
    Comparison {
        n_a: a.len(),
        n_b: b.len(),
        mean_a: ma,
        mean_b: mb,
        median_a: median(&mut a.to_vec()),
        median_b: median(&mut b.to_vec()),
        diff: ma - mb,
        ci95: (ma - mb - half, ma - mb + half),
        welch_t,
        welch_p,
        u,
        z,
        p,
        rank_biserial: 2.0 * u / (na * nb) - 1.0,
        prob_superiority: u / (na * nb),
        hodges_lehmann: median(&mut diffs),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_scipy() {
        // scipy.stats.mannwhitneyu(a, b, method="asymptotic", use_continuity=True):
        //   U = 72.0, p = 0.03019507777167903
        // scipy.stats.ttest_ind(a, b, equal_var=False): t = 2.519905832268192,
        //   p = 0.022196652768535673, 95% CI (0.016504442501099323, 0.18749555749890062)
        let a = [0.80, 0.83, 0.75, 0.91, 0.62, 0.88, 0.79, 0.79, 0.95, 0.70];
        let b = [0.71, 0.66, 0.79, 0.58, 0.74, 0.69, 0.81, 0.60, 0.72];
        let c = compare(&a, &b);
        assert_eq!(c.u, 72.0);
        assert!((c.p - 0.030_195_077_771_679_03).abs() < 1e-9, "p = {}", c.p);
        assert!((c.welch_t - 2.519_905_832_268_192).abs() < 1e-9);
        assert!(
            (c.welch_p - 0.022_196_652_768_535_673).abs() < 1e-7,
            "{}",
            c.welch_p
        );
        assert!((c.ci95.0 - 0.016_504_442_501_099_323).abs() < 1e-7);
        assert!((c.ci95.1 - 0.187_495_557_498_900_62).abs() < 1e-7);
        assert!((c.rank_biserial - (2.0 * 72.0 / 90.0 - 1.0)).abs() < 1e-12);
    }

    #[test]
    fn identical_samples_are_not_different() {
        let a = [1.0, 2.0, 3.0, 4.0];
        let c = compare(&a, &a);
        assert_eq!(c.u, 8.0);
        assert!(c.p > 0.99);
        assert_eq!(c.hodges_lehmann, 0.0);
    }
}
