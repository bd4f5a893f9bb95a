//! Spatially random material strength, as the random finite element method
//! of Griffiths & Fenton (2001) uses it: a lognormal field with a given mean,
//! coefficient of variation and scales of fluctuation, locally averaged over
//! each particle.
//!
//! The standard Gaussian field G is generated exactly on a regular grid by
//! circulant embedding (Dietrich & Newsam 1997): the covariance on a grid
//! twice the size, wrapped periodically, is diagonalised by the 2D FFT, and
//! G = Re FFT(sqrt(lambda / M) eps) with eps complex standard normal. The
//! grid is fixed in space: points at multiples of the spacing (a sixteenth
//! of the shortest scale of fluctuation unless the case sets it) over the
//! material's extent, so a seed gives the same soil on any mesh of it.
//! Each particle takes the mean of G over the grid points in its square
//! (side sqrt(V_p)), or the nearest point's value where its square holds
//! none, so a particle's value is a local average, as an element's is in
//! the RFEM; then c_p = exp(mu_ln + sigma_ln G_p), sigma_ln^2 = ln(1 + v^2),
//! mu_ln = ln(mean) - sigma_ln^2 / 2. The generation is serial and seeded,
//! so a seed gives the same field on any thread count.
//!
//! Where the scales of fluctuation are long against the grid, the embedded
//! covariance has negative eigenvalues; set to zero they distort the
//! field's covariance. The share they hold is reported, and past
//! [`MAX_DISTORTION`] the field is refused.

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
    /// The grid's spacing, m; None: [`default_spacing`].
    pub spacing: Option<f64>,
}

/// The grid resolves the shortest scale of fluctuation in 16 spacings: a
/// Markov field's correlation falls by 12% from one point to the next.
pub fn default_spacing(theta: [f64; 2]) -> f64 {
    theta
        .iter()
        .copied()
        .filter(|t| t.is_finite())
        .fold(f64::INFINITY, f64::min)
        / 16.0
}

/// The share of the embedded covariance that clipping its negative
/// eigenvalues may change before a field is refused: past it the field's
/// variance and correlation are not what was asked.
pub const MAX_DISTORTION: f64 = 0.01;

/// Below this share the clipping is rounding, and not reported.
pub const ROUNDING_DISTORTION: f64 = 1e-9;

/// Why a field cannot be made as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FieldError {
    #[error(
        "the scales of fluctuation are too long for the {nx} x {ny} point grid to embed: {:.1}% of its covariance is lost (at most {:.0}%); shorten theta, or use inf for a direction without variation",
        100.0 * distortion,
        100.0 * MAX_DISTORTION
    )]
    Distorted {
        nx: usize,
        ny: usize,
        distortion: f64,
    },
    #[error(
        "a grid of {nx} x {ny} points at a spacing of {spacing} m is too large (at most 2^22 points); set random_field.spacing larger"
    )]
    TooLarge { nx: usize, ny: usize, spacing: f64 },
}

/// A field's values per particle, and the share of its embedded covariance
/// that was clipped (0 where none was).
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub factors: Vec<f64>,
    pub distortion: f64,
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
/// embedding; row-major (index i + nx j); with the share of the embedded
/// covariance clipped.
pub fn gaussian_grid(
    nx: usize,
    ny: usize,
    d: f64,
    f: &Lognormal,
) -> Result<(Vec<f64>, f64), FieldError> {
    let mut rng = SplitMix(f.seed);
    if f.theta[0].is_infinite() && f.theta[1].is_infinite() {
        // one value per realisation
        let (g, _) = rng.normals();
        return Ok((vec![g; nx * ny], 0.0));
    }
    if nx * ny > 1 << 22 {
        return Err(FieldError::TooLarge { nx, ny, spacing: d });
    }
    // the embedding: at least twice the grid, grown (three times at most)
    // until the spectrum is non-negative to 1e-8 of its largest; what stays
    // negative then is clipped, and its share measured
    let (mut mx, mut my) = (2 * nx.max(2), 2 * ny.max(2));
    let mut grown = 0;
    let mut planner = FftPlanner::<f64>::new();
    let (lambda, distortion) = loop {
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
        if min >= -1e-8 * max || grown == 3 || 4 * mx * my > 1 << 24 {
            let negative: f64 = c.iter().map(|z| (-z.re).max(0.0)).sum();
            let total: f64 = c.iter().map(|z| z.re.abs()).sum();
            let clipped = c.into_iter().map(|z| z.re.max(0.0)).collect::<Vec<f64>>();
            break (clipped, negative / total);
        }
        mx *= 2;
        my *= 2;
        grown += 1;
    };
    if distortion > MAX_DISTORTION {
        return Err(FieldError::Distorted { nx, ny, distortion });
    }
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
    Ok((g, distortion))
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
/// the particle's square. The grid covers `extent` (the material's
/// [[x_lo, y_lo], [x_hi, y_hi]]) at multiples of the spacing.
pub fn lognormal_factors(
    x: &[[f64; 2]],
    volume: &[f64],
    extent: [[f64; 2]; 2],
    f: &Lognormal,
) -> Result<Field, FieldError> {
    if x.is_empty() {
        return Ok(Field {
            factors: Vec::new(),
            distortion: 0.0,
        });
    }
    let d = f.spacing.unwrap_or_else(|| default_spacing(f.theta));
    let d = if d.is_finite() {
        d
    } else {
        // no variation anywhere: one value; any grid will do
        (extent[1][0] - extent[0][0])
            .max(extent[1][1] - extent[0][1])
            .max(1.0)
    };
    // a point at every multiple of d that the extent reaches, rounding aside
    let snap = |v: f64, up: bool| {
        let k = v / d;
        let k = if (k - k.round()).abs() < 1e-6 {
            k.round()
        } else if up {
            k.ceil()
        } else {
            k.floor()
        };
        k as i64
    };
    let (i0, j0) = (snap(extent[0][0], false), snap(extent[0][1], false));
    let (i1, j1) = (snap(extent[1][0], true), snap(extent[1][1], true));
    let (nx, ny) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
    let lo = [i0 as f64 * d, j0 as f64 * d];
    let (g, distortion) = gaussian_grid(nx, ny, d, f)?;
    let s2 = (1.0 + f.cov * f.cov).ln();
    let (s, mu) = (s2.sqrt(), -0.5 * s2);
    let factors = x
        .iter()
        .zip(volume)
        .map(|(p, &v)| {
            let a = 0.5 * v.sqrt();
            // the points in the particle's square, or the nearest one
            // (a point on the square's edge is in it, whatever the rounding
            // of the mesh's coordinates)
            let range = |k: usize, n: usize| {
                let at = |t: f64| (t - lo[k]) / d;
                let first = (at(p[k] - a) - 1e-6).ceil().max(0.0) as usize;
                let last = ((at(p[k] + a) + 1e-6).floor().max(0.0) as usize).min(n - 1);
                if first <= last {
                    first..=last
                } else {
                    let near = (at(p[k]).round().max(0.0) as usize).min(n - 1);
                    near..=near
                }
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
        .collect();
    Ok(Field {
        factors,
        distortion,
    })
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
            spacing: None,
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
                let (g, lost) = gaussian_grid(n, n, d, &f(seed)).unwrap();
                assert!(lost < 1e-12, "{lost}");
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
            spacing: Some(0.02),
        };
        let (mut sum, mut sum2, runs) = (0.0, 0.0, 1000);
        let x = [[0.5, 0.5], [0.6, 0.55]];
        let v = [1e-4, 1e-4];
        let box1 = [[0.4, 0.4], [0.7, 0.7]];
        let c = |f: &Lognormal| lognormal_factors(&x, &v, box1, f).unwrap().factors;
        for seed in 0..runs {
            let c = c(&Lognormal { seed, ..f });
            sum += c[0];
            sum2 += c[0] * c[0];
        }
        let r = runs as f64;
        let mean = sum / r;
        let cov = (sum2 / r - mean * mean).sqrt() / mean;
        assert!((mean - 1.0).abs() < 4.0 * 0.3 / r.sqrt(), "mean {mean}");
        assert!((cov - 0.3).abs() < 0.03, "cov {cov}");
        let again = c(&Lognormal { seed: 7, ..f });
        assert_eq!(again, c(&Lognormal { seed: 7, ..f }));
        assert_ne!(again, c(&Lognormal { seed: 8, ..f }));
    }

    /// theta infinite: one value per realisation, the same at every particle.
    #[test]
    fn an_infinite_scale_gives_one_value_per_realisation() {
        let f = field(f64::INFINITY, Correlation::Markov, 3);
        let x: Vec<[f64; 2]> = (0..50).map(|i| [0.1 * i as f64, 0.05 * i as f64]).collect();
        let c = lognormal_factors(&x, &vec![0.01; 50], [[0.0, 0.0], [5.0, 2.5]], &f)
            .unwrap()
            .factors;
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
                    [[1.4, 1.4], [2.6, 2.6]],
                    &field(0.2, Correlation::Markov, seed),
                )
                .unwrap()
                .factors;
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

    /// The grid is fixed in space: two meshes of one soil, their particles
    /// in other places and of other sizes, see one field. A particle the
    /// size of a grid square holds one point, and two meshes with a
    /// particle there give it the same strength.
    #[test]
    fn a_seed_gives_the_same_soil_on_any_mesh() {
        let f = field(1.0, Correlation::Markov, 11);
        let d = default_spacing(f.theta);
        let extent = [[0.0, 0.0], [5.0, 5.0]];
        // mesh A: particles of side d at every other point; mesh B: at
        // every third, and some of side 4 d between
        let at = |i: usize, j: usize| [i as f64 * d, j as f64 * d];
        let a: Vec<[f64; 2]> = (0..40).map(|k| at(2 * k, k)).collect();
        let mut b: Vec<[f64; 2]> = (0..40).map(|k| at(2 * k, k)).collect();
        b.extend((0..20).map(|k| at(3 * k + 1, 5)));
        let va = vec![0.5 * d * d; a.len()];
        let mut vb = vec![0.5 * d * d; 40];
        vb.extend(vec![16.0 * d * d; 20]);
        let fa = lognormal_factors(&a, &va, extent, &f).unwrap().factors;
        let fb = lognormal_factors(&b, &vb, extent, &f).unwrap().factors;
        assert_eq!(fa[..], fb[..40]);
        assert!(fa.iter().any(|&c| (c - fa[0]).abs() > 1e-3));
        // a larger extent moves the embedding, so the field differs: the
        // soil's extent is the material's, the same on every mesh of it
        let other = lognormal_factors(&a, &va, [[0.0, 0.0], [6.0, 5.0]], &f).unwrap();
        assert_ne!(fa, other.factors);
    }

    /// Scales of fluctuation far longer than the soil cannot be embedded:
    /// refused with the share lost, not made with less variance than asked.
    #[test]
    fn a_field_the_grid_cannot_embed_is_refused_with_its_loss() {
        let x = [[0.5, 0.5]];
        let f = Lognormal {
            spacing: Some(0.05),
            ..field(16.0, Correlation::Markov, 1)
        };
        let e = lognormal_factors(&x, &[1e-4], [[0.0, 0.0], [1.0, 1.0]], &f).unwrap_err();
        match e {
            FieldError::Distorted { distortion, .. } => assert!(distortion > MAX_DISTORTION),
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("shorten theta"), "{e}");
        // at scales the grid embeds, nothing is lost
        let ok = lognormal_factors(
            &x,
            &[1e-4],
            [[0.0, 0.0], [4.0, 4.0]],
            &field(0.5, Correlation::Markov, 1),
        );
        assert_eq!(ok.unwrap().distortion, 0.0);
    }
}
