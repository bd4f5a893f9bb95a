//! The Newton correction K δ = R: GMRES on the tangent itself, right-
//! preconditioned by factors kept from an earlier iteration, refactored only
//! when they stop paying.
//!
//! - The factors are the LDLᵀ of K's symmetric part ([`Ldlt`], AMD-ordered),
//!   in single precision: a few GMRES iterations whether K is symmetric or
//!   EVS or non-associated flow make it not. Where fresh factors do not
//!   bring GMRES to the tolerance, the pattern's LDLᵀ goes to double
//!   precision; where that fails too (an indefinite symmetric part), faer's
//!   LU of K itself ([`Lu`]) takes over for the rest of the stage.
//! - Factors are reused while GMRES converges in fewer iterations than a
//!   factorisation costs (counted in multiply-adds, not timed: the same
//!   choices, and so the same bits, on any machine and thread count).
//! - Each solve is to the relative residual its caller asks, never below
//!   1e-10: Newton asks an inexact Newton's forcing term, of the order of
//!   its |R|, so that its iterates keep their quadratic rate; the arc's
//!   bordered solves ask 1e-10, an exact solve's.

use super::krylov::{Gmres, Outcome};
use super::sparse::{Ldlt, Lu, Pattern, Singular};

/// GMRES's tightest relative residual: an exact solve's, to Newton.
pub const TOLERANCE: f64 = 1e-10;
/// Or, where K's conditioning puts that under rounding, a normwise
/// backward error |R - K x| / (|K| |x| + |R|) (infinity norms) of 1000
/// machine epsilons: as good as a direct solve gives.
pub const BACKWARD: f64 = 1000.0 * f64::EPSILON;
/// GMRES's basis before a restart.
const RESTART: usize = 40;
/// Iterations allowed with factors fresh from this matrix, at least: more
/// where a factorisation is worth more of them, since the LU that comes
/// next costs several LDLᵀ factorisations (at 0.025 m a capped 40 sent 119
/// solves to the LU and took 1100 s).
const FRESH_ITERATIONS: usize = 40;

/// What the linear solves cost over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearCounts {
    pub solves: u64,
    /// Numeric factorisations: LDLᵀ of the symmetric part, LU of the whole.
    pub ldlt_factorisations: u64,
    pub lu_factorisations: u64,
    /// GMRES iterations (each one solve with the factors).
    pub krylov_iterations: u64,
}

impl std::ops::Add for LinearCounts {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        LinearCounts {
            solves: self.solves + o.solves,
            ldlt_factorisations: self.ldlt_factorisations + o.ldlt_factorisations,
            lu_factorisations: self.lu_factorisations + o.lu_factorisations,
            krylov_iterations: self.krylov_iterations + o.krylov_iterations,
        }
    }
}

enum Factors {
    None,
    Ldlt,
    Lu,
}

/// The linear solver of one pattern.
pub struct Linear {
    ldlt: Ldlt,
    /// faer's LU, its symbolic analysis made on first need.
    lu: Option<Lu>,
    current: Factors,
    /// A fresh LDLᵀ failed: LU for the rest of the stage.
    lu_only: bool,
    /// The last solve with kept factors cost more than half a
    /// factorisation: refactor before the next.
    refresh: bool,
    gmres: Gmres,
    /// Scratch for |K|'s row sums.
    rows: Vec<f64>,
    pub counts: LinearCounts,
    /// Seconds in numeric factorisations (for the report only).
    pub factor_seconds: f64,
}

impl Linear {
    pub fn new(p: &Pattern) -> Result<Self, Singular> {
        Ok(Linear {
            ldlt: Ldlt::new(p)?,
            lu: None,
            current: Factors::None,
            lu_only: false,
            refresh: false,
            gmres: Gmres::new(p.n_eq, RESTART),
            rows: vec![0.0; p.n_eq],
            counts: LinearCounts::default(),
            factor_seconds: 0.0,
        })
    }

    /// A new stage: the LDLᵀ is tried again.
    pub fn begin_stage(&mut self) {
        self.lu_only = false;
    }

    /// Multiply-adds of one LDLᵀ factorisation of this pattern.
    pub fn multiply_adds(&self) -> f64 {
        self.ldlt.multiply_adds
    }

    /// GMRES iterations worth one factorisation.
    fn stale_limit(&self) -> usize {
        (self.ldlt.iterations_per_factorisation.round() as usize).clamp(2, 40)
    }

    /// GMRES iterations allowed with fresh LDLᵀ factors before the LU.
    fn fresh_limit(&self) -> usize {
        ((4.0 * self.ldlt.iterations_per_factorisation).round() as usize)
            .clamp(FRESH_ITERATIONS, 400)
    }

    /// x with |R - K x| <= tolerance |R| (at least [`TOLERANCE`]), K of
    /// pattern `p` with `values`.
    pub fn solve(
        &mut self,
        p: &Pattern,
        values: &[f64],
        rhs: &[f64],
        x: &mut [f64],
        tolerance: f64,
    ) -> Result<Outcome, Singular> {
        let tolerance = tolerance.max(TOLERANCE);
        self.counts.solves += 1;
        if !matches!(self.current, Factors::None) && !self.refresh {
            let limit = self.stale_limit();
            let out = self.gmres_with_current(p, values, rhs, x, tolerance, limit);
            if out.converged {
                self.refresh = out.iterations > limit / 2;
                return Ok(out);
            }
        }
        self.refresh = false;
        // fresh LDLᵀ factors: single precision, then double
        while !self.lu_only {
            self.counts.ldlt_factorisations += 1;
            let clock = std::time::Instant::now();
            let factored = self.ldlt.factor(p, values);
            self.factor_seconds += clock.elapsed().as_secs_f64();
            if factored.is_ok() {
                self.current = Factors::Ldlt;
                let limit = self.fresh_limit();
                let out = self.gmres_with_current(p, values, rhs, x, tolerance, limit);
                if out.converged {
                    return Ok(out);
                }
            }
            if self.ldlt.double_precision {
                self.lu_only = true;
            } else {
                self.ldlt.to_double();
            }
        }
        self.current = Factors::None;
        if self.lu.is_none() {
            self.lu = Some(Lu::new(p)?);
        }
        self.counts.lu_factorisations += 1;
        let clock = std::time::Instant::now();
        let factored = self.lu.as_mut().expect("made above").factor(p, values);
        self.factor_seconds += clock.elapsed().as_secs_f64();
        factored?;
        self.current = Factors::Lu;
        let out = self.gmres_with_current(p, values, rhs, x, tolerance, FRESH_ITERATIONS);
        if out.converged {
            Ok(out)
        } else {
            self.current = Factors::None;
            Err(Singular(format!(
                "GMRES on its own LU reached {:.1e} of the residual",
                out.relative_residual
            )))
        }
    }

    fn gmres_with_current(
        &mut self,
        p: &Pattern,
        values: &[f64],
        rhs: &[f64],
        x: &mut [f64],
        tolerance: f64,
        limit: usize,
    ) -> Outcome {
        let apply = |v: &[f64], y: &mut [f64]| p.apply(values, v, y);
        let mut out = match self.current {
            Factors::Ldlt => {
                let ldlt = &mut self.ldlt;
                self.gmres
                    .solve(rhs, x, tolerance, limit, apply, |r| ldlt.solve(r))
            }
            Factors::Lu => {
                let lu = self.lu.as_mut().expect("LU factors");
                self.gmres
                    .solve(rhs, x, tolerance, limit, apply, |r| lu.solve(r))
            }
            Factors::None => unreachable!("GMRES without factors"),
        };
        self.counts.krylov_iterations += out.iterations as u64;
        if !out.converged && out.relative_residual.is_finite() {
            let r = self.gmres.residual();
            out.converged = backward_error(p, values, rhs, x, r, &mut self.rows) <= BACKWARD;
        }
        out
    }
}

/// |r| / (|K| |x| + |b|) in infinity norms, K of pattern `p` with `values`.
fn backward_error(
    p: &Pattern,
    values: &[f64],
    b: &[f64],
    x: &[f64],
    r: &[f64],
    rows: &mut [f64],
) -> f64 {
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    // the largest row sum of |K|, by columns
    rows.fill(0.0);
    for j in 0..p.n_eq {
        for q in p.col_ptr[j]..p.col_ptr[j + 1] {
            rows[p.row_idx[q]] += values[q].abs();
        }
    }
    inf(r) / (inf(rows) * inf(x) + inf(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Csr;

    /// A chain of `n` nodes, x free but at node 0, each two-node cell
    /// reaching its neighbours' nodes too (as EVS's ring does): a banded,
    /// structurally symmetric pattern of width five.
    fn chain(n: usize) -> Pattern {
        let cells: Vec<u32> = (0..n as u32 - 1).collect();
        let cell_nodes: Vec<[u32; 4]> = cells.iter().map(|&c| [c, c + 1, c, c]).collect();
        let mut ring = Csr::default();
        ring.offsets.push(0);
        for &c in &cells {
            let lo = c.saturating_sub(1);
            let hi = (c + 2).min(n as u32 - 1);
            ring.items.extend(lo..=hi);
            ring.offsets.push(ring.items.len() as u32);
        }
        let mut free = vec![[1.0, 0.0]; n];
        free[0] = [0.0, 0.0];
        let active: Vec<u32> = (0..n as u32).collect();
        Pattern::build::<2>(&cells, &cell_nodes, &ring, &free, &active)
    }

    /// Values a_ij = f(i, j) on the pattern.
    fn values(p: &Pattern, f: impl Fn(usize, usize) -> f64) -> Vec<f64> {
        let mut v = vec![0.0; p.nnz()];
        for j in 0..p.n_eq {
            for q in p.col_ptr[j]..p.col_ptr[j + 1] {
                v[q] = f(p.row_idx[q], j);
            }
        }
        v
    }

    /// A stiffness-like diagonal with an unsymmetric coupling, as EVS's.
    fn unsymmetric(i: usize, j: usize) -> f64 {
        match i.abs_diff(j) {
            0 => 4.0 + (i % 3) as f64,
            1 => {
                if i < j {
                    -1.5
                } else {
                    -0.5
                }
            }
            _ => {
                if i < j {
                    0.3
                } else {
                    -0.2
                }
            }
        }
    }

    fn residual(p: &Pattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
        let mut ax = vec![0.0; x.len()];
        p.apply(v, x, &mut ax);
        let r: f64 = ax.iter().zip(b).map(|(a, b)| (a - b) * (a - b)).sum();
        let bb: f64 = b.iter().map(|b| b * b).sum();
        (r / bb).sqrt()
    }

    #[test]
    fn an_unsymmetric_tangent_is_solved_to_the_tolerance_through_its_symmetric_part() {
        let p = chain(60);
        let v = values(&p, unsymmetric);
        let b: Vec<f64> = (0..p.n_eq).map(|i| 1.0 + (i as f64 * 0.37).sin()).collect();
        let mut x = vec![0.0; p.n_eq];
        let mut lin = Linear::new(&p).unwrap();
        let out = lin.solve(&p, &v, &b, &mut x, TOLERANCE).unwrap();
        assert!(
            out.iterations > 1,
            "the symmetric part is not the matrix: {out:?}"
        );
        assert!(residual(&p, &v, &x, &b) <= TOLERANCE, "{out:?}");
        // the same as a direct LU solve
        let mut lu = Lu::new(&p).unwrap();
        lu.factor(&p, &v).unwrap();
        let mut direct = b.clone();
        lu.solve(&mut direct);
        let err = x
            .iter()
            .zip(&direct)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{err}");
        assert_eq!(
            (lin.counts.ldlt_factorisations, lin.counts.lu_factorisations),
            (1, 0)
        );
    }

    #[test]
    fn a_symmetric_tangent_takes_two_iterations_in_single_precision() {
        let p = chain(40);
        let v = values(&p, |i, j| unsymmetric(i.min(j), i.max(j)));
        let b = vec![1.0; p.n_eq];
        let mut x = vec![0.0; p.n_eq];
        let mut lin = Linear::new(&p).unwrap();
        let out = lin.solve(&p, &v, &b, &mut x, TOLERANCE).unwrap();
        // the factors' rounding, 1e-7, then 1e-14
        assert_eq!(out.iterations, 2, "{out:?}");
        assert!(!lin.ldlt.double_precision);
    }

    #[test]
    fn kept_factors_solve_a_nearby_tangent_without_refactoring() {
        let p = chain(60);
        let mut lin = Linear::new(&p).unwrap();
        let b = vec![1.0; p.n_eq];
        let mut x = vec![0.0; p.n_eq];
        // symmetric, so that the fresh factors are exact, and a tangent
        // within 1e-6 of them: two iterations, under what a factorisation
        // of even this small a system costs
        let symmetric = |i: usize, j: usize| unsymmetric(i.min(j), i.max(j));
        lin.solve(&p, &values(&p, symmetric), &b, &mut x, TOLERANCE)
            .unwrap();
        let nearby = values(&p, |i, j| {
            symmetric(i, j) * (1.0 + 1e-6 * ((i + j) % 5) as f64)
        });
        lin.solve(&p, &nearby, &b, &mut x, TOLERANCE).unwrap();
        assert!(residual(&p, &nearby, &x, &b) <= TOLERANCE);
        assert_eq!(lin.counts.ldlt_factorisations, 1, "{:?}", lin.counts);
        // a tangent far from the factors' is refactored
        let far = values(&p, |i, j| {
            symmetric(i, j) * (1.0 + 0.5 * ((i + j) % 3) as f64)
        });
        lin.solve(&p, &far, &b, &mut x, TOLERANCE).unwrap();
        assert!(residual(&p, &far, &x, &b) <= TOLERANCE);
        assert_eq!(lin.counts.ldlt_factorisations, 2, "{:?}", lin.counts);
    }

    /// Springs in series, one of them 1e-7 of the others: single precision
    /// cannot hold the factors of so ill-conditioned a matrix, and double
    /// can, to a backward error under rounding's but not to 1e-10 of R.
    #[test]
    fn an_ill_conditioned_tangent_takes_the_factors_to_double_precision() {
        let p = chain(41);
        let k = |e: usize| {
            if e == 20 {
                1e-7
            } else {
                1.0 + 0.1 * (e % 4) as f64
            }
        };
        // equation e is node e + 1; spring e joins nodes e and e + 1
        let v = values(&p, |i, j| match i.abs_diff(j) {
            0 => k(i) + if i + 1 < p.n_eq { k(i + 1) } else { 0.0 },
            1 => -k(i.max(j)),
            _ => 0.0,
        });
        let b: Vec<f64> = (0..p.n_eq).map(|i| 1.0 + (i % 7) as f64).collect();
        let mut x = vec![0.0; p.n_eq];
        let mut lin = Linear::new(&p).unwrap();
        let out = lin.solve(&p, &v, &b, &mut x, TOLERANCE).unwrap();
        let r = residual(&p, &v, &x, &b);
        assert!(r > TOLERANCE && r < 1e-6, "{r}, {out:?}");
        let mut rows = vec![0.0; p.n_eq];
        let mut rv = vec![0.0; p.n_eq];
        p.apply(&v, &x, &mut rv);
        rv.iter_mut().zip(&b).for_each(|(a, b)| *a = b - *a);
        assert!(backward_error(&p, &v, &b, &x, &rv, &mut rows) <= BACKWARD);
        assert!(lin.ldlt.double_precision, "{:?}", lin.counts);
        assert_eq!(
            (lin.counts.ldlt_factorisations, lin.counts.lu_factorisations),
            (2, 0)
        );
    }

    /// A rotation-like coupling: the symmetric part is zero off the
    /// diagonal and singular on it, so no LDLᵀ exists; the LU solves it.
    #[test]
    fn a_singular_symmetric_part_falls_back_to_the_lu() {
        let p = chain(21);
        let v = values(&p, |i, j| match i.abs_diff(j) {
            0 => {
                if i % 2 == 0 {
                    0.0
                } else {
                    1e-3
                }
            }
            1 => {
                if i < j {
                    1.0
                } else {
                    -1.0
                }
            }
            _ => 0.0,
        });
        let b: Vec<f64> = (0..p.n_eq).map(|i| (i + 1) as f64).collect();
        let mut x = vec![0.0; p.n_eq];
        let mut lin = Linear::new(&p).unwrap();
        lin.solve(&p, &v, &b, &mut x, TOLERANCE).unwrap();
        assert!(residual(&p, &v, &x, &b) <= TOLERANCE);
        assert_eq!(lin.counts.lu_factorisations, 1, "{:?}", lin.counts);
    }
}
