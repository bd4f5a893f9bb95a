//! Constitutive models: linear elasticity and Tresca plasticity, in plane
//! strain with sigma_zz kept. Stress is `[xx, yy, xy, zz]`, tension positive;
//! a strain increment is `[xx, yy, gamma_xy]`.

/// A constitutive update, generic so that elastic-only cases skip the
/// return mapping at compile time.
pub trait Material: Send + Sync + Clone + std::fmt::Debug {
    /// Update `stress` by the strain increment `de`, adding to `eps_p` the
    /// equivalent plastic strain increment.
    fn update(&self, stress: &mut [f64; 4], de: [f64; 3], eps_p: &mut f64);
    fn elastic(&self) -> &Elastic;
}

/// Isotropic linear elasticity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    pub e: f64,
    pub nu: f64,
    /// Lame's first parameter and the shear modulus.
    pub lambda: f64,
    pub g: f64,
}

impl Elastic {
    pub fn new(e: f64, nu: f64) -> Self {
        let g = e / (2.0 * (1.0 + nu));
        let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        Elastic { e, nu, lambda, g }
    }

    /// Constrained (oedometric) modulus E (1 - nu) / ((1 + nu)(1 - 2 nu)).
    pub fn oedometric(&self) -> f64 {
        self.lambda + 2.0 * self.g
    }

    /// Trial stress: the elastic predictor.
    #[inline]
    pub fn add_increment(&self, s: &mut [f64; 4], de: [f64; 3]) {
        let vol = de[0] + de[1];
        s[0] += self.lambda * vol + 2.0 * self.g * de[0];
        s[1] += self.lambda * vol + 2.0 * self.g * de[1];
        s[2] += self.g * de[2];
        s[3] += self.lambda * vol;
    }
}

impl Material for Elastic {
    #[inline]
    fn update(&self, stress: &mut [f64; 4], de: [f64; 3], _eps_p: &mut f64) {
        self.add_increment(stress, de);
    }
    fn elastic(&self) -> &Elastic {
        self
    }
}

/// Tresca (undrained clay): (sigma_1 - sigma_3) / 2 <= c over the three
/// principal stresses. Return mapping in principal space with the main plane
/// and both corners (de Souza Neto, Peric and Owen 2008, ch. 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tresca {
    pub elastic: Elastic,
    /// Undrained shear strength c.
    pub c: f64,
}

/// Which return the Tresca update took, for tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Return {
    Elastic,
    MainPlane,
    /// sigma_1 = sigma_2 after return.
    RightCorner,
    /// sigma_2 = sigma_3 after return.
    LeftCorner,
}

impl Tresca {
    /// The update, telling which return it took.
    pub fn update_with_return(&self, s: &mut [f64; 4], de: [f64; 3], eps_p: &mut f64) -> Return {
        self.elastic.add_increment(s, de);
        // In-plane principal stresses and direction; zz is principal already.
        let centre = 0.5 * (s[0] + s[1]);
        let half = 0.5 * (s[0] - s[1]);
        // not hypot: stresses are far from overflow, and libm's hypot took
        // a third of the footing's stress update
        let radius = (half * half + s[2] * s[2]).sqrt();
        let (pa, pb, pz) = (centre + radius, centre - radius, s[3]);
        // pa >= pb, so sigma_1 = max(pa, pz) and sigma_3 = min(pb, pz)
        let two_c = 2.0 * self.c;
        let f = pa.max(pz) - pb.min(pz) - two_c;
        if f <= 0.0 {
            return Return::Elastic;
        }
        let mut p = [pa, pb, pz];
        // order[0] is the index of sigma_1, order[2] of sigma_3
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| p[j].total_cmp(&p[i]));
        let (s1, s2, s3) = (p[order[0]], p[order[1]], p[order[2]]);
        let g2 = 2.0 * self.elastic.g;
        // Main plane: flow (1, 0, -1).
        let dg = f / (2.0 * g2);
        let (mut n1, mut n2, mut n3) = (s1 - g2 * dg, s2, s3 + g2 * dg);
        let mut dep = [dg, 0.0, -dg];
        let kind = if n1 >= s2 && n3 <= s2 {
            Return::MainPlane
        } else if n1 < s2 {
            // Right corner: sigma_1 = sigma_2, flows (1,0,-1) and (0,1,-1).
            let fa = f;
            let fb = s2 - s3 - two_c;
            let (ga, gb) = ((2.0 * fa - fb) / (3.0 * g2), (2.0 * fb - fa) / (3.0 * g2));
            n1 = s1 - g2 * ga;
            n2 = s2 - g2 * gb;
            n3 = s3 + g2 * (ga + gb);
            dep = [ga, gb, -(ga + gb)];
            Return::RightCorner
        } else {
            // Left corner: sigma_2 = sigma_3, flows (1,0,-1) and (1,-1,0).
            let fa = f;
            let fb = s1 - s2 - two_c;
            let (ga, gb) = ((2.0 * fa - fb) / (3.0 * g2), (2.0 * fb - fa) / (3.0 * g2));
            n1 = s1 - g2 * (ga + gb);
            n2 = s2 + g2 * gb;
            n3 = s3 + g2 * ga;
            dep = [ga + gb, -gb, -ga];
            Return::LeftCorner
        };
        p[order[0]] = n1;
        p[order[1]] = n2;
        p[order[2]] = n3;
        // Back to xy with the unchanged in-plane directions.
        let (cos2, sin2) = if radius > 0.0 {
            (half / radius, s[2] / radius)
        } else {
            (1.0, 0.0)
        };
        let (c_new, r_new) = (0.5 * (p[0] + p[1]), 0.5 * (p[0] - p[1]));
        s[0] = c_new + r_new * cos2;
        s[1] = c_new - r_new * cos2;
        s[2] = r_new * sin2;
        s[3] = p[2];
        *eps_p += (2.0 / 3.0 * (dep[0] * dep[0] + dep[1] * dep[1] + dep[2] * dep[2])).sqrt();
        kind
    }

    /// (sigma_1 - sigma_3) / 2 - c.
    pub fn yield_function(&self, s: &[f64; 4]) -> f64 {
        let centre = 0.5 * (s[0] + s[1]);
        let radius = (0.5 * (s[0] - s[1])).hypot(s[2]);
        let p = [centre + radius, centre - radius, s[3]];
        let max = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = p.iter().copied().fold(f64::INFINITY, f64::min);
        0.5 * (max - min) - self.c
    }
}

impl Material for Tresca {
    #[inline]
    fn update(&self, stress: &mut [f64; 4], de: [f64; 3], eps_p: &mut f64) {
        self.update_with_return(stress, de, eps_p);
    }
    fn elastic(&self) -> &Elastic {
        &self.elastic
    }
}

/// Any model, for cases that mix them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    Elastic(Elastic),
    Tresca(Tresca),
}

impl Model {
    /// The Tresca materials of a list, in order (the others left out).
    pub fn tresca_of(models: &[Model]) -> Vec<Tresca> {
        models
            .iter()
            .filter_map(|m| {
                if let Model::Tresca(t) = m {
                    Some(*t)
                } else {
                    None
                }
            })
            .collect()
    }
}

impl Material for Model {
    #[inline]
    fn update(&self, stress: &mut [f64; 4], de: [f64; 3], eps_p: &mut f64) {
        match self {
            Model::Elastic(m) => m.update(stress, de, eps_p),
            Model::Tresca(m) => m.update(stress, de, eps_p),
        }
    }
    fn elastic(&self) -> &Elastic {
        match self {
            Model::Elastic(m) => m,
            Model::Tresca(m) => &m.elastic,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clay() -> Tresca {
        Tresca {
            elastic: Elastic::new(200e6, 0.495),
            c: 100e3,
        }
    }

    fn principal(s: &[f64; 4]) -> [f64; 3] {
        let c = 0.5 * (s[0] + s[1]);
        let r = (0.5 * (s[0] - s[1])).hypot(s[2]);
        let mut p = [c + r, c - r, s[3]];
        p.sort_by(|a, b| b.total_cmp(a));
        p
    }

    fn check_return(start: [f64; 4], de: [f64; 3], want: Return) {
        let m = clay();
        let mut s = start;
        let mut ep = 0.0;
        let kind = m.update_with_return(&mut s, de, &mut ep);
        assert_eq!(kind, want, "stress {s:?}");
        // on the yield surface to rounding
        assert!(
            m.yield_function(&s).abs() < 1e-9 * m.c,
            "f = {}",
            m.yield_function(&s)
        );
        // Tresca is pressure-independent: the mean stress is the trial's
        let mut trial = start;
        m.elastic.add_increment(&mut trial, de);
        let mean = |s: &[f64; 4]| (s[0] + s[1] + s[3]) / 3.0;
        assert!((mean(&s) - mean(&trial)).abs() < 1e-9 * m.c);
        assert!(ep > 0.0);
        // principal directions in the plane are kept
        let angle = |s: &[f64; 4]| (2.0 * s[2]).atan2(s[0] - s[1]);
        if (trial[0] - trial[1]).hypot(trial[2]) > 1.0 && (s[0] - s[1]).hypot(s[2]) > 1.0 {
            assert!((angle(&s) - angle(&trial)).abs() < 1e-9);
        }
        let p = principal(&s);
        match want {
            Return::RightCorner => assert!((p[0] - p[1]).abs() < 1e-9 * m.c, "{p:?}"),
            Return::LeftCorner => assert!((p[1] - p[2]).abs() < 1e-9 * m.c, "{p:?}"),
            _ => {}
        }
    }

    #[test]
    fn elastic_increment_below_yield_is_elastic() {
        let m = clay();
        let mut s = [0.0; 4];
        let mut ep = 0.0;
        assert_eq!(
            m.update_with_return(&mut s, [1e-4, -1e-4, 0.0], &mut ep),
            Return::Elastic
        );
        let g = m.elastic.g;
        assert!((s[0] - 2.0 * g * 1e-4).abs() < 1e-6 && s[3].abs() < 1e-6 && ep == 0.0);
    }

    #[test]
    fn tresca_main_plane_return() {
        // pure shear in the plane: sigma_zz stays in the middle
        check_return(
            [-100e3, -100e3, 0.0, -100e3],
            [0.0, 0.0, 3e-3],
            Return::MainPlane,
        );
        // oblique principal axes
        check_return(
            [-50e3, -200e3, 30e3, -120e3],
            [2e-3, -1e-3, 1e-3],
            Return::MainPlane,
        );
        check_return([0.0, 0.0, 0.0, 0.0], [1e-3, -1e-3, 0.0], Return::MainPlane);
    }

    #[test]
    fn tresca_right_corner_return() {
        // sigma_xx and sigma_zz both well above sigma_yy: sigma_1 = sigma_2 after return
        let mut start = [-100e3, -100e3, 0.0, -100e3];
        // uniaxial-like compression in y with zz following x
        start[3] = 40e3;
        start[0] = 40e3;
        check_return(start, [0.0, -3e-3, 0.0], Return::RightCorner);
    }

    #[test]
    fn tresca_left_corner_return() {
        // extension in y with x and zz both low: sigma_2 = sigma_3 after return
        check_return(
            [-40e3, 0.0, 0.0, -40e3],
            [0.0, 3e-3, 0.0],
            Return::LeftCorner,
        );
    }

    #[test]
    fn elastic_model_is_plane_strain_hooke() {
        let m = Elastic::new(200e6, 0.3);
        let mut s = [0.0; 4];
        m.add_increment(&mut s, [1e-3, 0.0, 0.0]);
        assert!((s[0] - m.oedometric() * 1e-3).abs() < 1e-6);
        assert!((s[1] - m.lambda * 1e-3).abs() < 1e-6 && (s[3] - s[1]).abs() < 1e-9);
        // E_oed of the benchmark soil gives c_d = 1940 m/s
        let soil = Elastic::new(200e6, 0.495);
        assert!(((soil.oedometric() / 1800.0).sqrt() - 1940.0).abs() < 5.0);
    }
}
