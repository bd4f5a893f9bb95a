//! Mohr–Coulomb plasticity (drained soil), perfectly plastic, with
//! associated or non-associated flow and an optional tension cut-off.
//!
//! In sorted principal stresses (sigma_1 >= sigma_2 >= sigma_3, tension
//! positive) the surface is the main plane
//!   (1 + sin phi) sigma_1 - (1 - sin phi) sigma_3 <= 2 c cos phi,
//! with the two planes it meets at the triaxial edges (sigma_1 = sigma_2,
//! compression; sigma_2 = sigma_3, extension) and the apex c cot phi where
//! all three meet. The plastic potential is the same with psi for phi.
//! The return is onto the main plane, an edge or the apex, whichever is
//! the first whose multipliers are positive and whose point is admissible
//! (Clausen, Damkilde and Andersen 2006, 2007; de Souza Neto, Peric and
//! Owen 2008, ch. 8), and its tangent is that return's derivative: not
//! symmetric when psi < phi. At phi = 0 it is Tresca.

use super::elastic::{Elastic, ElasticSpec};
use super::principal::{self, ActiveSet, Plane, Principal, Projection};
use super::{Material, Strain, Stress, Tangent};
use serde::{Deserialize, Serialize};

/// Mohr–Coulomb soil.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MohrCoulomb {
    elastic: Elastic,
    /// Cohesion c, Pa.
    pub c: f64,
    /// sin phi and sin psi.
    sin_phi: f64,
    sin_psi: f64,
    /// Tension cut-off: no principal stress above it (infinite: none).
    pub tension: f64,
    /// The main plane's and the two edges' return constants, which c and
    /// the cut-off do not change: built once, not per particle and step.
    own: [Option<ActiveSet>; 3],
}

/// Which return the update took.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Return {
    Elastic,
    MainPlane,
    /// sigma_1 = sigma_2 after return (triaxial compression).
    CompressionEdge,
    /// sigma_2 = sigma_3 after return (triaxial extension).
    ExtensionEdge,
    /// All three principal stresses at c cot phi.
    Apex,
    /// On the tension cut-off, perhaps with Mohr–Coulomb's planes too.
    TensionCutOff,
}

/// The planes, indexed: 0 the main plane, 1 the compression edge's other
/// plane, 2 the extension edge's, 3-5 the cut-off on sigma_1, 2, 3.
const MAIN: usize = 0;

/// The active sets tried, in order: Mohr–Coulomb's alone (plane, edges,
/// apex), then with the cut-off (sigma_1 cut first: sorted, sigma_2 is cut
/// only if sigma_1 is).
const SETS: [([usize; 3], usize, Return); 13] = [
    ([0, 0, 0], 1, Return::MainPlane),
    ([0, 1, 0], 2, Return::CompressionEdge),
    ([0, 2, 0], 2, Return::ExtensionEdge),
    ([0, 1, 2], 3, Return::Apex),
    ([3, 0, 0], 1, Return::TensionCutOff),
    ([3, 4, 0], 2, Return::TensionCutOff),
    ([3, 4, 5], 3, Return::TensionCutOff),
    ([0, 3, 0], 2, Return::TensionCutOff),
    ([0, 1, 3], 3, Return::TensionCutOff),
    ([0, 2, 3], 3, Return::TensionCutOff),
    ([0, 3, 4], 3, Return::TensionCutOff),
    ([0, 1, 4], 3, Return::TensionCutOff),
    ([1, 3, 4], 3, Return::TensionCutOff),
];

impl MohrCoulomb {
    pub fn new(elastic: Elastic, c: f64, sin_phi: f64, sin_psi: f64, tension: f64) -> Self {
        let mut m = MohrCoulomb {
            elastic,
            c,
            sin_phi,
            sin_psi,
            tension,
            own: [None; 3],
        };
        let planes = m.planes(c);
        m.own = std::array::from_fn(|k| {
            let (set, n, _) = SETS[k];
            ActiveSet::new(&elastic, &planes, &set[..n])
        });
        m
    }

    /// (1 + sin phi) sigma_1 - (1 - sin phi) sigma_3 - 2 c cos phi over
    /// the principal stresses, or the cut-off's sigma_1 - sigma_t where
    /// that is larger.
    pub fn yield_function(&self, s: &Stress) -> f64 {
        let pr = Principal::of(s);
        let o = pr.order();
        let (s1, s3) = (pr.values[o[0]], pr.values[o[2]]);
        let cos_phi = (1.0 - self.sin_phi * self.sin_phi).sqrt();
        ((1.0 + self.sin_phi) * s1 - (1.0 - self.sin_phi) * s3 - 2.0 * self.c * cos_phi)
            .max(s1 - self.tension)
    }

    /// The apex c cot phi (infinite at phi = 0).
    pub fn apex(&self) -> f64 {
        self.apex_at(self.c)
    }

    fn apex_at(&self, c: f64) -> f64 {
        if self.sin_phi > 0.0 {
            c * (1.0 - self.sin_phi * self.sin_phi).sqrt() / self.sin_phi
        } else {
            f64::INFINITY
        }
    }

    /// The planes at cohesion `c`.
    fn planes(&self, c: f64) -> [Plane; 6] {
        let (sp, sq) = (self.sin_phi, self.sin_psi);
        let b = 2.0 * c * (1.0 - sp * sp).sqrt();
        let (a1, a3) = (1.0 + sp, -(1.0 - sp));
        let (g1, g3) = (1.0 + sq, -(1.0 - sq));
        let cut = |k: usize| {
            let mut a = [0.0; 3];
            a[k] = 1.0;
            Plane {
                a,
                g: a,
                b: self.tension,
            }
        };
        [
            Plane {
                a: [a1, 0.0, a3],
                g: [g1, 0.0, g3],
                b,
            },
            Plane {
                a: [0.0, a1, a3],
                g: [0.0, g1, g3],
                b,
            },
            Plane {
                a: [a1, a3, 0.0],
                g: [g1, g3, 0.0],
                b,
            },
            cut(0),
            cut(1),
            cut(2),
        ]
    }

    /// The return of the sorted trial `s` at cohesion `c` and which it
    /// was, with its Jacobian if `JACOBIAN`; None if `s` is admissible.
    fn project<const JACOBIAN: bool>(&self, c: f64, s: [f64; 3]) -> Option<(Projection, Return)> {
        let planes = self.planes(c);
        let f = |k: usize, x: &[f64; 3]| {
            let a = planes[k].a;
            a[0] * x[0] + a[1] * x[1] + a[2] * x[2] - planes[k].b
        };
        if f(MAIN, &s) <= 0.0 && s[0] <= self.tension {
            return None;
        }
        let tol = 1e-12 * (c + s[0].abs() + s[2].abs());
        let mut best: Option<(f64, Projection, Return)> = None;
        // without a cut-off, only Mohr–Coulomb's own sets and planes
        let (sets, checked) = if self.tension.is_finite() {
            (&SETS[..], 6)
        } else {
            (&SETS[..4], 3)
        };
        for (k, &(set, n, kind)) in sets.iter().enumerate() {
            let (p, dg) = if kind == Return::Apex {
                // the last of Mohr–Coulomb's: where plane and edges fail, the
                // stress is the apex whatever the flow (at psi = 0 the flows
                // have no volumetric part to reach it: a tensile failure)
                (self.onto_apex(c, s), [0.0; 3])
            } else {
                // the cut-off's sets are built here (their b is not their
                // constants' business, but a case with one is rare)
                let built;
                let active = match self.own.get(k) {
                    Some(own) => own.as_ref(),
                    None => {
                        built = ActiveSet::new(&self.elastic, &planes, &set[..n]);
                        built.as_ref()
                    }
                };
                match active {
                    Some(a) => a.onto::<JACOBIAN>(&planes, s),
                    None => continue,
                }
            };
            if dg[..n].iter().any(|&x| x < 0.0) {
                continue;
            }
            let violation = (0..checked)
                .map(|k| f(k, &p.stress))
                .fold(f64::NEG_INFINITY, f64::max);
            if violation <= tol {
                return Some((p, kind));
            }
            if best.as_ref().is_none_or(|held| violation < held.0) {
                best = Some((violation, p, kind));
            }
        }
        // none within rounding of the surface: the least violating
        best.map(|(_, p, k)| (p, k))
    }

    /// The apex itself: the plastic strain whatever it takes, D^-1 (s - apex),
    /// and nothing of the trial kept.
    fn onto_apex(&self, c: f64, s: [f64; 3]) -> Projection {
        let a = self.apex_at(c);
        let (l, g) = (self.elastic.lambda, self.elastic.g);
        let d = [s[0] - a, s[1] - a, s[2] - a];
        let tr = d[0] + d[1] + d[2];
        // D^-1 = (I - lambda / (3 lambda + 2G) 1 1^T) / 2G
        let k = l / (3.0 * l + 2.0 * g);
        Projection {
            stress: [a; 3],
            plastic: d.map(|x| (x - k * tr) / (2.0 * g)),
            jacobian: [[0.0; 3]; 3],
            planes: 3,
        }
    }

    /// The update, telling which return it took; with the trial stress
    /// and the sorted Jacobian for the tangent.
    pub fn update_with_return(
        &self,
        s: &mut Stress,
        de: Strain,
        eps_p: &mut f64,
    ) -> (Return, [[f64; 3]; 3]) {
        self.returned::<true>(self.c, s, de, eps_p)
    }

    /// [`MohrCoulomb::update_with_return`] at cohesion `c`, the Jacobian
    /// only if `JACOBIAN` (the explicit step needs none).
    #[inline]
    fn returned<const JACOBIAN: bool>(
        &self,
        c: f64,
        s: &mut Stress,
        de: Strain,
        eps_p: &mut f64,
    ) -> (Return, [[f64; 3]; 3]) {
        self.elastic.add_increment(s, de);
        let pr = Principal::of(s);
        let order = pr.order();
        let sorted = order.map(|i| pr.values[i]);
        let Some((r, kind)) = self.project::<JACOBIAN>(c, sorted) else {
            return (Return::Elastic, [[0.0; 3]; 3]);
        };
        let mut p = [0.0; 3];
        for (k, &i) in order.iter().enumerate() {
            p[i] = r.stress[k];
        }
        // back to xy on the unchanged in-plane axes
        *s = pr.stress(p);
        let e = r.plastic;
        *eps_p += (2.0 / 3.0 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])).sqrt();
        (kind, r.jacobian)
    }

    /// The cohesion at this particle's strength.
    #[inline]
    fn cohesion(&self, state: &MohrCoulombState) -> f64 {
        self.c * state.strength
    }
}

/// What a Mohr–Coulomb particle remembers: its equivalent plastic strain,
/// and its cohesion over the material's (a random field's, else 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MohrCoulombState {
    pub eps_p: f64,
    pub strength: f64,
}

impl Default for MohrCoulombState {
    fn default() -> Self {
        MohrCoulombState {
            eps_p: 0.0,
            strength: 1.0,
        }
    }
}

impl Material for MohrCoulomb {
    type State = MohrCoulombState;

    #[inline]
    fn update(&self, stress: &mut Stress, de: Strain, state: &mut MohrCoulombState) {
        let c = self.cohesion(state);
        self.returned::<false>(c, stress, de, &mut state.eps_p);
    }

    fn update_with_tangent(
        &self,
        stress: &mut Stress,
        de: Strain,
        state: &mut MohrCoulombState,
    ) -> Tangent {
        let c = self.cohesion(state);
        let mut trial = *stress;
        self.elastic.add_increment(&mut trial, de);
        let (kind, jac) = self.returned::<true>(c, stress, de, &mut state.eps_p);
        if kind == Return::Elastic {
            let d = self.elastic.matrix();
            return [d[0], d[1], d[2]];
        }
        principal::tangent(
            &self.elastic,
            &trial,
            stress,
            &jac,
            c.max(1e-6 * self.elastic.g),
        )
    }

    fn scale_strength(&self, state: &mut MohrCoulombState, factor: f64) -> bool {
        state.strength *= factor;
        true
    }

    fn strength(&self, state: &MohrCoulombState) -> Option<f64> {
        Some(self.c * state.strength)
    }

    const STATE_WORDS: usize = 2;

    fn state_to_words(state: &MohrCoulombState, out: &mut [f64]) {
        out[0] = state.eps_p;
        out[1] = state.strength;
    }

    fn state_from_words(words: &[f64]) -> MohrCoulombState {
        MohrCoulombState {
            eps_p: words[0],
            strength: words[1],
        }
    }

    /// c / F and tan phi / F; tan psi / F too, so that psi stays at most phi.
    fn reduced(&self, factor: f64) -> Self {
        let sin_of_tan = |t: f64| t / (1.0 + t * t).sqrt();
        let tan_of_sin = |s: f64| s / (1.0 - s * s).sqrt();
        MohrCoulomb::new(
            self.elastic,
            self.c / factor,
            sin_of_tan(tan_of_sin(self.sin_phi) / factor),
            sin_of_tan(tan_of_sin(self.sin_psi) / factor),
            self.tension,
        )
    }

    fn elastic(&self) -> &Elastic {
        &self.elastic
    }

    fn plastic_strain(state: &MohrCoulombState) -> f64 {
        state.eps_p
    }

    /// Jaky's K0 = 1 - sin phi.
    fn k0(&self) -> f64 {
        1.0 - self.sin_phi
    }

    fn non_associated(&self) -> bool {
        self.sin_psi < self.sin_phi
    }
}

/// `model = "mohr-coulomb"`: E, nu, `cohesion`, `friction_angle` and
/// `dilation_angle` in degrees, and an optional `tension_cutoff`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MohrCoulombSpec {
    #[serde(rename = "E")]
    pub e: f64,
    pub nu: f64,
    pub cohesion: f64,
    pub friction_angle: f64,
    /// psi, 0 <= psi <= phi; psi = phi is associated flow.
    pub dilation_angle: f64,
    /// The largest principal stress the soil carries, Pa; without it, the
    /// apex c cot phi.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tension_cutoff: Option<f64>,
}

impl MohrCoulombSpec {
    /// The model, or the key that is wrong and why.
    pub fn build(&self) -> Result<MohrCoulomb, (&'static str, String)> {
        let elastic = ElasticSpec {
            e: self.e,
            nu: self.nu,
        }
        .build()?;
        let (c, phi, psi) = (self.cohesion, self.friction_angle, self.dilation_angle);
        if !(c >= 0.0 && c.is_finite()) {
            return Err(("cohesion", format!("cohesion = {c} must be 0 or more")));
        }
        if !(0.0..60.0).contains(&phi) {
            return Err((
                "friction_angle",
                format!("friction_angle = {phi} must be in [0, 60) degrees"),
            ));
        }
        if !(psi >= 0.0 && psi <= phi) {
            return Err((
                "dilation_angle",
                format!("dilation_angle = {psi} must be in [0, friction_angle = {phi}] degrees"),
            ));
        }
        if c == 0.0 && phi == 0.0 {
            return Err((
                "cohesion",
                "cohesion = 0 with friction_angle = 0 has no strength".to_string(),
            ));
        }
        let tension = self.tension_cutoff.unwrap_or(f64::INFINITY);
        if self
            .tension_cutoff
            .is_some_and(|t| !(t >= 0.0 && t.is_finite()))
        {
            return Err((
                "tension_cutoff",
                format!("tension_cutoff = {tension} must be 0 or more"),
            ));
        }
        Ok(MohrCoulomb::new(
            elastic,
            c,
            phi.to_radians().sin(),
            psi.to_radians().sin(),
            tension,
        ))
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn strength_reduction_divides_c_and_tan_phi_and_keeps_psi_under_phi() {
        let spec = |phi: f64, psi: f64| MohrCoulombSpec {
            e: 1e7,
            nu: 0.3,
            cohesion: 12e3,
            friction_angle: phi,
            dilation_angle: psi,
            tension_cutoff: None,
        };
        for (phi, psi) in [(20.0, 0.0), (35.0, 35.0), (40.0, 10.0)] {
            let m = spec(phi, psi).build().unwrap();
            for f in [0.5, 1.0, 1.37, 3.0] {
                let r = m.reduced(f);
                let tan = |s: f64| s / (1.0 - s * s).sqrt();
                assert!((r.c - 12e3 / f).abs() < 1e-9);
                let want = f64::tan(phi.to_radians()) / f;
                assert!(
                    (tan(r.sin_phi) - want).abs() < 1e-14 * want.max(1.0),
                    "{phi} {f}"
                );
                let want = f64::tan(psi.to_radians()) / f;
                assert!(
                    (tan(r.sin_psi) - want).abs() < 1e-14 * want.max(1.0),
                    "{psi} {f}"
                );
                assert!(r.sin_psi <= r.sin_phi);
                assert_eq!(r.elastic, m.elastic);
            }
        }
    }

    use super::*;
    use crate::material::Tresca;

    /// c = 10 kPa, phi = 30 degrees, psi as given.
    fn sand(psi: f64) -> MohrCoulomb {
        MohrCoulombSpec {
            e: 20e6,
            nu: 0.3,
            cohesion: 10e3,
            friction_angle: 30.0,
            dilation_angle: psi,
            tension_cutoff: None,
        }
        .build()
        .unwrap()
    }

    /// A stress whose in-plane principal values are `pa`, `pb` on axes
    /// turned by `theta`, and sigma_zz = `pz`.
    fn stress(pa: f64, pb: f64, pz: f64, theta: f64) -> Stress {
        let (c, r) = (0.5 * (pa + pb), 0.5 * (pa - pb));
        let (c2, s2) = ((2.0 * theta).cos(), (2.0 * theta).sin());
        [c + r * c2, c - r * c2, r * s2, pz]
    }

    fn sorted(s: &Stress) -> [f64; 3] {
        let pr = Principal::of(s);
        pr.order().map(|i| pr.values[i])
    }

    /// The return of the trial `t` (no increment), its kind and stress.
    fn ret(m: &MohrCoulomb, t: Stress) -> (Return, Stress, f64) {
        let (mut s, mut ep) = (t, 0.0);
        let (kind, _) = m.update_with_return(&mut s, [0.0; 3], &mut ep);
        (kind, s, ep)
    }

    /// Each region's return, associated and not: the point is on the
    /// active planes to 1e-10 of the stresses and inside the others, the
    /// in-plane axes are kept, and the trial minus the point is D times a
    /// positive combination of the active planes' flows.
    #[test]
    fn each_region_returns_onto_its_planes_along_its_flows() {
        let cases = [
            (stress(-50e3, -100e3, -250e3, 0.3), Return::MainPlane),
            (stress(-60e3, -300e3, -70e3, 1.1), Return::CompressionEdge),
            (stress(-20e3, -250e3, -245e3, -0.4), Return::ExtensionEdge),
            (stress(50e3, 30e3, 40e3, 0.7), Return::Apex),
        ];
        for psi in [30.0, 10.0, 0.0] {
            let m = sand(psi);
            let planes = m.planes(m.c);
            for (trial, want) in cases {
                let (kind, s, ep) = ret(&m, trial);
                assert_eq!(kind, want, "psi {psi}: {trial:?} -> {s:?}");
                assert!(ep > 0.0);
                let (t, p) = (sorted(&trial), sorted(&s));
                let scale = 1e-10 * t.iter().fold(m.c, |a, x| a.max(x.abs()));
                let active: &[usize] = match kind {
                    Return::MainPlane => &[0],
                    Return::CompressionEdge => &[0, 1],
                    Return::ExtensionEdge => &[0, 2],
                    _ => &[0, 1, 2],
                };
                for (k, pl) in planes[..3].iter().enumerate() {
                    let f = pl.a.iter().zip(&p).map(|(a, x)| a * x).sum::<f64>() - pl.b;
                    if active.contains(&k) {
                        assert!(f.abs() < scale, "psi {psi} {kind:?}: plane {k} f = {f}");
                    } else {
                        assert!(f < scale, "psi {psi} {kind:?}: plane {k} violated, {f}");
                    }
                }
                if kind == Return::Apex {
                    assert!(p.iter().all(|x| (x - m.apex()).abs() < scale), "{p:?}");
                    continue;
                }
                let angle = |s: &Stress| (2.0 * s[2]).atan2(s[0] - s[1]);
                assert!((angle(&s) - angle(&trial)).abs() < 1e-12);
                // D^-1 (t - p) = sum dgamma_k g_k, dgamma_k >= 0: solve on
                // the first active flows by least squares and check the rest
                let (l, g) = (m.elastic.lambda, m.elastic.g);
                let d: Vec<f64> = (0..3).map(|i| t[i] - p[i]).collect();
                let tr: f64 = d.iter().sum();
                let de: Vec<f64> = d
                    .iter()
                    .map(|x| (x - l / (3.0 * l + 2.0 * g) * tr) / (2.0 * g))
                    .collect();
                let gs: Vec<[f64; 3]> = active.iter().map(|&k| planes[k].g).collect();
                let mult = least_squares(&gs, &de);
                for (i, x) in de.iter().enumerate() {
                    let fit: f64 = gs.iter().zip(&mult).map(|(g, m)| g[i] * m).sum();
                    assert!(
                        (fit - x).abs() < 1e-9 * ep,
                        "psi {psi} {kind:?}: flow {fit} vs {x}"
                    );
                }
                assert!(mult.iter().all(|&x| x > 0.0), "{mult:?}");
            }
        }
    }

    /// Least-squares multipliers of one or two flows `g` for `x`.
    fn least_squares(g: &[[f64; 3]], x: &[f64]) -> Vec<f64> {
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
        if g.len() == 1 {
            return vec![dot(&g[0], x) / dot(&g[0], &g[0])];
        }
        let (a, b, c) = (dot(&g[0], &g[0]), dot(&g[0], &g[1]), dot(&g[1], &g[1]));
        let (r0, r1) = (dot(&g[0], x), dot(&g[1], x));
        let det = a * c - b * b;
        vec![(c * r0 - b * r1) / det, (a * r1 - b * r0) / det]
    }

    #[test]
    fn in_steady_simple_shear_psi_0_sand_flows_at_sin_phi() {
        // Davis: a non-associated soil with psi = 0 shears on its velocity
        // characteristics at tau / sigma_n = sin phi, not tan phi. Simple
        // shear (no normal strains) from K0: the flow turns the principal
        // axes to 45 degrees, where sigma_xx = sigma_yy and tau / sigma_yy
        // = sin phi; the mean stress stays (no volume change)
        for phi in [22.2f64, 30.0, 35.26] {
            let m = MohrCoulombSpec {
                e: 0.84e6,
                nu: 0.3,
                cohesion: 0.0,
                friction_angle: phi,
                dilation_angle: 0.0,
                tension_cutoff: None,
            }
            .build()
            .unwrap();
            let k0 = 1.0 - phi.to_radians().sin();
            let mut s: Stress = [-k0 * 1e3, -1e3, 0.0, -k0 * 1e3];
            let mean0 = (s[0] + s[1] + s[3]) / 3.0;
            let mut state = MohrCoulombState::default();
            for _ in 0..20_000 {
                m.update(&mut s, [0.0, 0.0, 1e-5], &mut state);
            }
            let ratio = s[2].abs() / -s[1];
            let want = phi.to_radians().sin();
            assert!(
                (ratio / want - 1.0).abs() < 1e-6,
                "phi {phi}: {ratio} against {want} ({s:?})"
            );
            assert!((s[0] / s[1] - 1.0).abs() < 1e-6, "{s:?}");
            assert!(
                ((s[0] + s[1] + s[3]) / 3.0 / mean0 - 1.0).abs() < 1e-9,
                "{s:?}"
            );
        }
    }

    /// At phi = psi = 0 the model is Tresca: the same stresses and the
    /// same tangents to rounding, over trials of every regime.
    #[test]
    fn at_zero_friction_it_is_tresca() {
        let mc = MohrCoulombSpec {
            e: 200e6,
            nu: 0.495,
            cohesion: 100e3,
            friction_angle: 0.0,
            dilation_angle: 0.0,
            tension_cutoff: None,
        }
        .build()
        .unwrap();
        let tr = Tresca {
            elastic: mc.elastic,
            c: 100e3,
            tension: f64::INFINITY,
        };
        let mut rand = crate::material::uniform(99);
        let mut kinds = std::collections::HashSet::new();
        for _ in 0..2000 {
            let start = [
                300e3 * rand(),
                300e3 * rand(),
                150e3 * rand(),
                300e3 * rand(),
            ];
            let de = [2e-3 * rand(), 2e-3 * rand(), 2e-3 * rand()];
            let (mut a, mut b) = (start, start);
            let (mut sa, mut sb) = (MohrCoulombState::default(), Default::default());
            let ta = mc.update_with_tangent(&mut a, de, &mut sa);
            let tb = tr.update_with_tangent(&mut b, de, &mut sb);
            let (kind, _) = mc.update_with_return(&mut start.clone(), de, &mut 0.0);
            kinds.insert(format!("{kind:?}"));
            for i in 0..4 {
                assert!(
                    (a[i] - b[i]).abs() < 1e-9 * 300e3,
                    "{start:?} {de:?}: {a:?} vs {b:?}"
                );
            }
            for r in 0..3 {
                for c in 0..3 {
                    assert!(
                        (ta[r][c] - tb[r][c]).abs() < 1e-8 * mc.elastic.g,
                        "{ta:?} vs {tb:?}"
                    );
                }
            }
            assert!(
                (sa.eps_p - sb.eps_p).abs() < 1e-12,
                "{} vs {}",
                sa.eps_p,
                sb.eps_p
            );
        }
        for k in ["Elastic", "MainPlane", "CompressionEdge", "ExtensionEdge"] {
            assert!(kinds.contains(k), "{kinds:?}");
        }
    }

    /// The tangent from `start` over `de` against central differences.
    fn assert_tangent_is_the_derivative(m: &MohrCoulomb, start: Stress, de: Strain) {
        let t = m.update_with_tangent(&mut start.clone(), de, &mut Default::default());
        let h = 1e-9;
        for c in 0..3 {
            let (mut up, mut down) = (de, de);
            up[c] += h;
            down[c] -= h;
            let (mut su, mut sd) = (start, start);
            m.update(&mut su, up, &mut Default::default());
            m.update(&mut sd, down, &mut Default::default());
            for r in 0..3 {
                let fd = (su[r] - sd[r]) / (2.0 * h);
                assert!(
                    (fd - t[r][c]).abs() < 1e-5 * m.elastic.g,
                    "{start:?}: D[{r}][{c}] = {} vs {fd} by differences",
                    t[r][c]
                );
            }
        }
    }

    /// In every region, associated and not (where the tangent is not
    /// symmetric), and on the cut-off.
    #[test]
    fn the_tangent_is_the_derivative_of_the_return_in_every_region() {
        let de = [1e-5, -2e-5, 1e-5];
        let cases = [
            (stress(-50e3, -60e3, -55e3, 0.2), Return::Elastic),
            (stress(-50e3, -100e3, -250e3, 0.3), Return::MainPlane),
            (stress(-60e3, -300e3, -70e3, 1.1), Return::CompressionEdge),
            (stress(-20e3, -250e3, -245e3, -0.4), Return::ExtensionEdge),
            (stress(50e3, 30e3, 40e3, 0.7), Return::Apex),
        ];
        let mut asymmetric = 0.0f64;
        for psi in [30.0, 10.0, 0.0] {
            let m = sand(psi);
            for (start, want) in cases {
                let (kind, _) = m.update_with_return(&mut start.clone(), de, &mut 0.0);
                assert_eq!(kind, want, "psi {psi}");
                assert_tangent_is_the_derivative(&m, start, de);
                let t = m.update_with_tangent(&mut start.clone(), de, &mut Default::default());
                asymmetric = asymmetric.max((t[0][1] - t[1][0]).abs() / m.elastic.g);
            }
        }
        // non-associated flow: the tangent is not symmetric
        assert!(asymmetric > 1e-2, "{asymmetric}");
        let cut = MohrCoulomb {
            tension: 5e3,
            ..sand(30.0)
        };
        for start in [
            stress(12e3, -10e3, -5e3, 0.4),
            stress(14e3, 13e3, -10e3, 0.1),
            stress(9e3, -3e3, -2e3, 0.6),
        ] {
            let de = [1e-5, 1e-6, 2e-6];
            let (kind, _) = cut.update_with_return(&mut start.clone(), de, &mut 0.0);
            assert_eq!(kind, Return::TensionCutOff, "{start:?}");
            assert_tangent_is_the_derivative(&cut, start, de);
        }
    }

    /// Biaxial compression in plane strain: sigma_xx held at -p while
    /// eps_yy is pushed; at failure sigma_yy is the closed form
    /// -(p (1 + sin phi) + 2 c cos phi) / (1 - sin phi), for associated
    /// and non-associated flow. sigma_xx is held by Newton on eps_xx with
    /// the tangent.
    #[test]
    fn biaxial_compression_fails_at_the_closed_form() {
        let p = 50e3;
        for psi in [30.0, 0.0] {
            let m = sand(psi);
            let mut s = [-p, -p, 0.0, -p];
            let mut st = MohrCoulombState::default();
            for _ in 0..200 {
                let mut de = [0.0, -1e-4, 0.0];
                for _ in 0..20 {
                    let (mut trial, mut t_st) = (s, st);
                    let t = m.update_with_tangent(&mut trial, de, &mut t_st);
                    let r = trial[0] + p;
                    if r.abs() < 1e-9 * p {
                        break;
                    }
                    de[0] -= r / t[0][0];
                }
                m.update(&mut s, de, &mut st);
            }
            let (sp, cp) = (m.sin_phi, (1.0 - m.sin_phi * m.sin_phi).sqrt());
            let want = -(p * (1.0 + sp) + 2.0 * m.c * cp) / (1.0 - sp);
            assert!((s[0] + p).abs() < 1e-8 * p, "{s:?}");
            assert!(
                (s[1] - want).abs() < 1e-10 * want.abs(),
                "psi {psi}: {} vs {want}",
                s[1]
            );
            assert!(st.eps_p > 1e-3);
        }
    }

    /// A random field scales c per particle: the apex, and so the whole
    /// surface's intercept, moves with it.
    #[test]
    fn a_particle_s_strength_scales_its_cohesion() {
        let m = sand(30.0);
        let mut st = MohrCoulombState::default();
        assert!(m.scale_strength(&mut st, 2.5));
        assert_eq!(m.strength(&st), Some(25e3));
        let mut s = [0.0; 4];
        for _ in 0..50 {
            m.update(&mut s, [1e-4, 1e-4, 0.0], &mut st);
        }
        let a = 2.5 * m.apex();
        assert!(
            (s[0] - a).abs() < 1e-10 * a && (s[3] - a).abs() < 1e-10 * a,
            "{s:?}"
        );
    }

    /// Stretched in both in-plane directions, the soil goes to the apex:
    /// every stress c cot phi, no shear, whatever the flow.
    #[test]
    fn a_pure_tension_path_returns_to_the_apex() {
        for psi in [30.0, 10.0, 0.0] {
            let m = sand(psi);
            let mut s = [-20e3, -20e3, 0.0, -20e3];
            let mut st = MohrCoulombState::default();
            for _ in 0..50 {
                m.update(&mut s, [1e-4, 1e-4, 0.0], &mut st);
            }
            let a = m.apex();
            assert!((a - 10e3 * 3f64.sqrt()).abs() < 1e-9 * a);
            for (i, x) in s.iter().enumerate() {
                let want = if i == 2 { 0.0 } else { a };
                assert!((x - want).abs() < 1e-10 * a, "psi {psi}: {s:?}");
            }
        }
    }

    /// Energy distance in principal space.
    fn energy(m: &MohrCoulomb, a: [f64; 3], b: [f64; 3]) -> f64 {
        let (l, g) = (m.elastic.lambda, m.elastic.g);
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let tr = d[0] + d[1] + d[2];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - l / (3.0 * l + 2.0 * g) * tr * tr) / (2.0 * g)
    }

    /// Associated, with a cut-off: every return is admissible and no
    /// admissible stress of many sampled is nearer the trial in the
    /// energy norm; without associated flow, every return is admissible.
    #[test]
    fn the_associated_return_is_the_closest_admissible_stress() {
        let mut rand = crate::material::uniform(7);
        for (psi, tension) in [
            (30.0, 8e3),
            (30.0, f64::INFINITY),
            (0.0, 8e3),
            (10.0, f64::INFINITY),
        ] {
            let m = MohrCoulomb {
                tension,
                ..sand(psi)
            };
            let mut kinds = std::collections::HashSet::new();
            for _ in 0..400 {
                let trial = [
                    150e3 * rand() - 50e3,
                    150e3 * rand() - 50e3,
                    80e3 * rand(),
                    150e3 * rand() - 50e3,
                ];
                let (kind, s, _) = ret(&m, trial);
                kinds.insert(format!("{kind:?}"));
                assert!(
                    m.yield_function(&s) < 1e-6,
                    "psi {psi}: {trial:?} -> {s:?} ({kind:?})"
                );
                if psi < 30.0 {
                    continue;
                }
                let (pt, ps) = (sorted(&trial), sorted(&s));
                let d = energy(&m, pt, ps);
                for _ in 0..200 {
                    let s3 = -300e3 * rand().abs();
                    let top = (m.tension).min(m.apex());
                    // the largest sigma_1 the surface allows over s3
                    let cap = ((1.0 - m.sin_phi) * s3
                        + 2.0 * m.c * (1.0 - m.sin_phi.powi(2)).sqrt())
                        / (1.0 + m.sin_phi);
                    let s3 = s3.min(top);
                    let s1 = s3 + (cap.min(top) - s3).max(0.0) * rand().abs();
                    let s2 = s3 + (s1 - s3) * rand().abs();
                    let t = [s1, s2, s3];
                    assert!(m.yield_function(&[s1, s2, 0.0, s3]) <= 1e-6);
                    assert!(
                        energy(&m, pt, t) >= d * (1.0 - 1e-9) - 1e-12,
                        "{t:?} nearer {pt:?} than {ps:?}"
                    );
                }
            }
            let want: &[&str] = if tension.is_finite() {
                &["Elastic", "MainPlane", "TensionCutOff"]
            } else {
                &["Elastic", "MainPlane", "Apex"]
            };
            for k in want {
                assert!(kinds.contains(*k), "{kinds:?}");
            }
        }
    }

    #[test]
    fn bad_keys_are_named() {
        let good = MohrCoulombSpec {
            e: 20e6,
            nu: 0.3,
            cohesion: 1e3,
            friction_angle: 30.0,
            dilation_angle: 10.0,
            tension_cutoff: None,
        };
        let with = |f: &dyn Fn(&mut MohrCoulombSpec)| {
            let mut s = good.clone();
            f(&mut s);
            s.build().map(|_| ()).map_err(|e| e.0)
        };
        assert_eq!(with(&|_| ()), Ok(()));
        assert_eq!(with(&|s| s.friction_angle = 60.0), Err("friction_angle"));
        assert_eq!(with(&|s| s.friction_angle = -1.0), Err("friction_angle"));
        assert_eq!(with(&|s| s.dilation_angle = 31.0), Err("dilation_angle"));
        assert_eq!(with(&|s| s.dilation_angle = -1.0), Err("dilation_angle"));
        assert_eq!(with(&|s| s.cohesion = -1.0), Err("cohesion"));
        assert_eq!(with(&|s| s.nu = 0.5), Err("nu"));
        assert_eq!(
            with(&|s| s.tension_cutoff = Some(-1.0)),
            Err("tension_cutoff")
        );
        assert_eq!(
            with(&|s| {
                s.cohesion = 0.0;
                s.friction_angle = 0.0;
                s.dilation_angle = 0.0
            }),
            Err("cohesion")
        );
        // Jaky
        let m = good.build().unwrap();
        assert!((m.k0() - 0.5).abs() < 1e-15);
    }

    /// The return is continuous, associated or not: trials a Pascal apart
    /// (each component) return at most a few Pascals apart, near the apex
    /// and the edges as well as far from them. A return that took another
    /// region's point on the wrong side of a boundary would jump by kPa.
    #[test]
    fn the_return_is_continuous_in_the_trial() {
        let mut rand = crate::material::uniform(7);
        for psi in [0.0, 10.0, 30.0] {
            let m = sand(psi);
            let mut kinds = std::collections::HashSet::new();
            let mut worst = 0.0f64;
            for k in 0..100_000 {
                // half of them around the apex (c cot phi = 17 kPa)
                let (centre, spread) = if k % 2 == 0 {
                    (25e3, 150e3)
                } else {
                    (25e3, 30e3)
                };
                let t: Stress = std::array::from_fn(|_| centre + spread * rand());
                let d: Stress = std::array::from_fn(|_| rand());
                let (ka, a, _) = ret(&m, t);
                let (_, b, _) = ret(&m, std::array::from_fn(|j| t[j] + d[j]));
                kinds.insert(format!("{ka:?}"));
                worst = worst.max((0..4).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max));
            }
            assert!(worst < 4.0, "psi {psi}: {worst} Pa for 1 Pa");
            assert_eq!(kinds.len(), 5, "psi {psi}: {kinds:?}");
        }
    }
}
