//! The statistics of the seed's tables, with Student's t from statrs: descriptive figures,
//! one-sample and paired t-tests (df, two-tailed p, mean difference, 95 % CI), Pearson's r
//! with its two-tailed p, and Cronbach's alpha. Each matches SciPy on the same data
//! (tests/tests/study_scipy.rs); sample variances divide by n - 1, as SPSS and SciPy's
//! `ddof=1` do.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Descriptive {
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub min: f64,
    pub max: f64,
}

pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Sample variance (n - 1).
pub fn variance(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() as f64 - 1.0)
}

pub fn describe(x: &[f64]) -> Descriptive {
    Descriptive {
        n: x.len(),
        mean: mean(x),
        sd: if x.len() > 1 {
            variance(x).sqrt()
        } else {
            f64::NAN
        },
        min: x.iter().copied().fold(f64::INFINITY, f64::min),
        max: x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// A t-test's result (Table 5.4's columns).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TTest {
    pub n: usize,
    pub t: f64,
    pub df: f64,
    /// Two-tailed.
    pub p: f64,
    pub mean_difference: f64,
    pub ci_low: f64,
    pub ci_high: f64,
}

/// Two-tailed p of `t` with `df` degrees of freedom.
fn two_tailed(t: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(d) if t.is_finite() => 2.0 * d.cdf(-t.abs()),
        _ => f64::NAN,
    }
}

/// The t value that leaves `(1 - level) / 2` in each tail.
fn critical(level: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(d) => d.inverse_cdf(0.5 + level / 2.0),
        Err(_) => f64::NAN,
    }
}

/// One-sample t-test of `x` against `mu`, with a 95 % CI of the mean difference. Fewer than
/// two values, or no spread, give NaN where a figure is undefined.
pub fn one_sample(x: &[f64], mu: f64) -> TTest {
    let n = x.len();
    let df = n as f64 - 1.0;
    let diff = mean(x) - mu;
    let se = (variance(x) / n as f64).sqrt();
    let t = diff / se;
    let half = critical(0.95, df) * se;
    TTest {
        n,
        t,
        df,
        p: two_tailed(t, df),
        mean_difference: diff,
        ci_low: diff - half,
        ci_high: diff + half,
    }
}

/// Paired t-test of `a - b` (SciPy's `ttest_rel(a, b)`).
pub fn paired(a: &[f64], b: &[f64]) -> TTest {
    let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| a - b).collect();
    one_sample(&d, 0.0)
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Correlation {
    pub n: usize,
    pub r: f64,
    /// Two-tailed.
    pub p: f64,
}

/// Pearson's r and its two-tailed p (t = r sqrt((n - 2) / (1 - r^2)), n - 2 df).
pub fn pearson(x: &[f64], y: &[f64]) -> Correlation {
    let n = x.len().min(y.len());
    let (mx, my) = (mean(&x[..n]), mean(&y[..n]));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (dx, dy) = (x[k] - mx, y[k] - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    let r = (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0);
    let df = n as f64 - 2.0;
    let p = if r.abs() == 1.0 {
        0.0
    } else {
        two_tailed(r * (df / (1.0 - r * r)).sqrt(), df)
    };
    Correlation { n, r, p }
}

/// The least-squares line y = a + b x.
pub fn fit_line(x: &[f64], y: &[f64]) -> (f64, f64) {
    let (mx, my) = (mean(x), mean(y));
    let sxy: f64 = x.iter().zip(y).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = x.iter().map(|x| (x - mx).powi(2)).sum();
    let b = sxy / sxx;
    (my - b * mx, b)
}

/// Cronbach's alpha of a subscale: `items[i][p]` is participant p's (scored) answer to item i.
pub fn cronbach_alpha(items: &[Vec<f64>]) -> f64 {
    let k = items.len() as f64;
    if items.len() < 2 {
        return f64::NAN;
    }
    let n = items[0].len();
    let totals: Vec<f64> = (0..n).map(|p| items.iter().map(|i| i[p]).sum()).collect();
    let item_var: f64 = items.iter().map(|i| variance(i)).sum();
    k / (k - 1.0) * (1.0 - item_var / variance(&totals))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_one_sample_test_of_a_known_set_matches_its_hand_computed_figures() {
        // mean 4, variance 2/3 (n - 1), n 4: t = (4 - 3) / (sqrt(2/3) / 2) = sqrt(6), df 3.
        let t = one_sample(&[3.0, 4.0, 5.0, 4.0], 3.0);
        assert!((t.t - 6f64.sqrt()).abs() < 1e-12);
        assert_eq!(t.df, 3.0);
        // Two-tailed p of t = sqrt(6) with 3 df (SciPy: 0.0917211).
        assert!((t.p - 0.091_721_113).abs() < 1e-8, "{}", t.p);
        assert!(t.ci_low < t.mean_difference && t.mean_difference < t.ci_high);
    }

    #[test]
    fn a_perfect_line_correlates_at_one_with_p_zero() {
        let x = [1.0, 2.0, 3.0, 4.0];
        let y = [2.0, 4.0, 6.0, 8.0];
        let c = pearson(&x, &y);
        assert!((c.r - 1.0).abs() < 1e-12 && c.p == 0.0);
        let (a, b) = fit_line(&x, &y);
        assert!(a.abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
    }

    #[test]
    fn identical_items_have_an_alpha_of_one() {
        let i = vec![1.0, 2.0, 4.0, 5.0];
        assert!((cronbach_alpha(&[i.clone(), i.clone(), i]) - 1.0).abs() < 1e-12);
    }
}
