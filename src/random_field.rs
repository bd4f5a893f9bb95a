//! Spatially random material strength, as the random finite element method
//! of Griffiths & Fenton (2001) uses it: a lognormal field with a given mean,
//! coefficient of variation and scales of fluctuation, locally averaged over
//! each particle.
//!
//! The standard Gaussian field G is generated exactly on a regular grid by
//! circulant embedding (Dietrich & Newsam 1997): the covariance on a grid
//! twice the size, wrapped periodically, is diagonalised by the 2D FFT, and
//! G = Re FFT(sqrt(lambda / M) eps) with eps complex standard normal. Each
//! particle takes the mean of G over the grid points in its square (side
//! sqrt(V_p), the grid spacing half the smallest side), so a particle's value
//! is a local average, as an element's is in the RFEM; then
//! c_p = exp(mu_ln + sigma_ln G_p), sigma_ln^2 = ln(1 + v^2),
//! mu_ln = ln(mean) - sigma_ln^2 / 2. The generation is serial and seeded,
//! so a seed gives the same field on any thread count.

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

/// The correlation function of ln c, of the lag scaled by the scales of
/// fluctuation: tau = sqrt((dx / theta_x)^2 + (dy / theta_y)^2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Correlation {
    /// rho = exp(-2 tau): Markov, Fenton's convention (theta the scale of fluctuation).
    Markov,
    /// rho = exp(-pi tau^2).
    Gaussian,
}

impl Correlation {
    pub fn rho(self, dx: f64, dy: f64, theta: [f64; 2]) -> f64 {
        let t = ((dx / theta[0]).powi(2) + (dy / theta[1]).powi(2)).sqrt();
        match self {
            Correlation::Markov => (-2.0 * t).exp(),
            Correlation::Gaussian => (-std::f64::consts::PI * t * t).exp(),
        }
    }
}

/// A lognormal field's statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lognormal {
    /// Coefficient of variation of the point values.
    pub cov: f64,
    /// Scales of fluctuation in x and y, m (infinite: fully correlated).
    pub theta: [f64; 2],
    pub correlation: Correlation,
    pub seed: u64,
}

/// SplitMix64: a small, well-known generator; the seed fixes every draw.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1).
    fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Two independent standard normals (Box-Muller).
    fn normals(&mut self) -> (f64, f64) {
        let (u, v) = (self.uniform(), self.uniform());
        let r = (-2.0 * u.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * v;
        (r * a.cos(), r * a.sin())
    }
}

/// A standard Gaussian field on `nx` x `ny` points spaced `d`, by circulant
/// embedding; row-major (index i + nx j).
pub fn gaussian_grid(nx: usize, ny: usize, d: f64, f: &Lognormal) -> Vec<f64> {
    let mut rng = SplitMix(f.seed);
    if f.theta[0].is_infinite() && f.theta[1].is_infinite() {
        // one value per realisation
        let (g, _) = rng.normals();
        return vec![g; nx * ny];
    }
    // the embedding: at least twice the grid, grown (three times at most)
    // until the spectrum is non-negative to 1e-8 of its largest; what stays
    // negative then (scales far beyond the grid) is set to zero, a small
    // error in a nearly uniform field
    let (mut mx, mut my) = (2 * nx.max(2), 2 * ny.max(2));
    let mut grown = 0;
    let mut planner = FftPlanner::<f64>::new();
    let lambda = loop {
        let mut c: Vec<Complex<f64>> = (0..mx * my)
            .map(|k| {
                let (i, j) = (k % mx, k / mx);
                let lag = |i: usize, m: usize| i.min(m - i) as f64 * d;
                Complex::new(f.correlation.rho(lag(i, mx), lag(j, my), f.theta), 0.0)
            })
            .collect();
        fft2(&mut planner, &mut c, mx, my);
        let max = c.iter().map(|z| z.re).fold(0.0, f64::max);
        let min = c.iter().map(|z| z.re).fold(f64::INFINITY, f64::min);
        if min >= -1e-8 * max || grown == 3 || mx * my > 1 << 22 {
            break c.into_iter().map(|z| z.re.max(0.0)).collect::<Vec<f64>>();
        }
        mx *= 2;
        my *= 2;
        grown += 1;
    };
    let m = (mx * my) as f64;
    let mut z: Vec<Complex<f64>> = lambda
        .iter()
        .map(|&l| {
            let (a, b) = rng.normals();
            Complex::new(a, b) * (l / m).sqrt()
        })
        .collect();
    fft2(&mut planner, &mut z, mx, my);
    let mut g = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            g.push(z[i + mx * j].re);
        }
    }
    g
}

/// In-place forward 2D FFT of a row-major `mx` x `my` array.
fn fft2(planner: &mut FftPlanner<f64>, a: &mut [Complex<f64>], mx: usize, my: usize) {
    planner.plan_fft_forward(mx).process(a);
    let mut col = vec![Complex::new(0.0, 0.0); my];
    let fy = planner.plan_fft_forward(my);
    for i in 0..mx {
        for j in 0..my {
            col[j] = a[i + mx * j];
        }
        fy.process(&mut col);
        for j in 0..my {
            a[i + mx * j] = col[j];
        }
    }
}

/// Per particle (positions `x`, volumes `volume`), its strength over the
/// mean: exp(mu_ln + sigma_ln G_p) / mean, with G_p the field's mean over
/// the particle's square.
pub fn lognormal_factors(x: &[[f64; 2]], volume: &[f64], f: &Lognormal) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let side = |v: f64| v.sqrt();
    let d = 0.5
        * volume
            .iter()
            .map(|&v| side(v))
            .fold(f64::INFINITY, f64::min);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (p, &v) in x.iter().zip(volume) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k] - 0.5 * side(v));
            hi[k] = hi[k].max(p[k] + 0.5 * side(v));
        }
    }
    let nx = ((hi[0] - lo[0]) / d).ceil() as usize + 1;
    let ny = ((hi[1] - lo[1]) / d).ceil() as usize + 1;
    let g = gaussian_grid(nx, ny, d, f);
    let s2 = (1.0 + f.cov * f.cov).ln();
    let (s, mu) = (s2.sqrt(), -0.5 * s2);
    x.iter()
        .zip(volume)
        .map(|(p, &v)| {
            let a = 0.5 * side(v);
            let range = |k: usize, n: usize| {
                let first = ((p[k] - a - lo[k]) / d).ceil().max(0.0) as usize;
                let last = (((p[k] + a - lo[k]) / d).floor() as usize).min(n - 1);
                first..=last.max(first)
            };
            let (mut sum, mut count) = (0.0, 0.0);
            for j in range(1, ny) {
                for i in range(0, nx) {
                    sum += g[i + nx * j];
                    count += 1.0;
                }
            }
            (mu + s * sum / count).exp()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(theta: f64, correlation: Correlation, seed: u64) -> Lognormal {
        Lognormal {
            cov: 0.5,
            theta: [theta, theta],
            correlation,
            seed,
        }
    }

    /// Over many realisations on a 24 x 24 grid: mean 0, variance 1 and the
    /// correlation at lags of 1 to 6 spacings as asked, each within four
    /// standard errors (N values of a product of standard normals: its
    /// standard error is about sqrt((1 + rho^2) / N_eff)).
    #[test]
    fn the_gaussian_field_has_the_asked_mean_variance_and_correlation() {
        for correlation in [Correlation::Markov, Correlation::Gaussian] {
            let (n, d, theta, runs) = (24, 0.25, 1.5, 300);
            let f = |seed| field(theta, correlation, seed);
            let (mut sum, mut sum2) = (0.0, 0.0);
            let mut lag = [0.0; 7];
            for seed in 0..runs {
                let g = gaussian_grid(n, n, d, &f(seed));
                // one point per realisation for the mean and variance: independent draws
                let v = g[n / 2 + n * (n / 2)];
                sum += v;
                sum2 += v * v;
                for (k, l) in lag.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for j in 0..n {
                        for i in 0..n - k {
                            s += g[i + n * j] * g[i + k + n * j];
                        }
                    }
                    *l += s / ((n - k) * n) as f64;
                }
            }
            let r = runs as f64;
            let mean = sum / r;
            let var = sum2 / r - mean * mean;
            assert!(mean.abs() < 4.0 / r.sqrt(), "{correlation:?}: mean {mean}");
            assert!(
                (var - 1.0).abs() < 4.0 * (2.0 / r).sqrt(),
                "{correlation:?}: variance {var}"
            );
            for (k, l) in lag.iter().enumerate().skip(1) {
                let want = correlation.rho(k as f64 * d, 0.0, [theta, theta]);
                let got = l / r;
                // the grid's rows are correlated over about theta / d points:
                // a realisation holds about (n d / theta)^2 independent values
                let n_eff = r * ((n as f64 * d / theta).powi(2)).max(1.0);
                let se = ((1.0 + want * want) / n_eff).sqrt();
                assert!(
                    (got - want).abs() < 4.0 * se,
                    "{correlation:?} lag {k}: {got} against {want} (se {se})"
                );
            }
        }
    }

    /// Point values (particles far smaller than theta): the lognormal mean
    /// and coefficient of variation as asked; a seed gives its field again.
    #[test]
    fn the_lognormal_strength_has_the_asked_mean_and_cov() {
        let f = Lognormal {
            cov: 0.3,
            theta: [0.2, 0.1],
            correlation: Correlation::Markov,
            seed: 0,
        };
        let (mut sum, mut sum2, runs) = (0.0, 0.0, 1000);
        let x = [[0.5, 0.5], [0.6, 0.55]];
        let v = [1e-4, 1e-4];
        for seed in 0..runs {
            let c = lognormal_factors(&x, &v, &Lognormal { seed, ..f });
            sum += c[0];
            sum2 += c[0] * c[0];
        }
        let r = runs as f64;
        let mean = sum / r;
        let cov = (sum2 / r - mean * mean).sqrt() / mean;
        assert!((mean - 1.0).abs() < 4.0 * 0.3 / r.sqrt(), "mean {mean}");
        assert!((cov - 0.3).abs() < 0.03, "cov {cov}");
        let again = lognormal_factors(&x, &v, &Lognormal { seed: 7, ..f });
        assert_eq!(
            again,
            lognormal_factors(&x, &v, &Lognormal { seed: 7, ..f })
        );
        assert_ne!(
            again,
            lognormal_factors(&x, &v, &Lognormal { seed: 8, ..f })
        );
    }

    /// theta infinite: one value per realisation, the same at every particle.
    #[test]
    fn an_infinite_scale_gives_one_value_per_realisation() {
        let f = field(f64::INFINITY, Correlation::Markov, 3);
        let x: Vec<[f64; 2]> = (0..50).map(|i| [0.1 * i as f64, 0.05 * i as f64]).collect();
        let c = lognormal_factors(&x, &vec![0.01; 50], &f);
        assert!(c.iter().all(|&v| v == c[0]) && c[0] != 1.0);
    }

    /// Averaging over a particle larger than theta cuts the variance.
    #[test]
    fn local_averages_vary_less_than_point_values() {
        let var = |volume: f64| {
            let (mut s, mut s2, runs) = (0.0, 0.0, 400);
            for seed in 0..runs {
                let c = lognormal_factors(
                    &[[2.0, 2.0]],
                    &[volume],
                    &field(0.2, Correlation::Markov, seed),
                );
                let l = c[0].ln();
                s += l;
                s2 += l * l;
            }
            let r = runs as f64;
            s2 / r - (s / r).powi(2)
        };
        let (point, averaged) = (var(1e-4), var(1.0));
        assert!(
            averaged < 0.3 * point,
            "ln c variance {averaged} over a 1 m square, {point} at a point"
        );
    }
}
