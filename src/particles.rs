//! Material points, stored as a structure of arrays for the solver's hot loops.

/// Stress components per particle: xx, yy, xy, zz (plane strain keeps zz).
pub const STRESS: usize = 4;

/// Every field is permuted when the solver puts particles back in cell order
/// (`solver::reorder`): a new field must be added there too. What a
/// material model remembers lives with the solver (`Solver::state`).
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Current position.
    pub x: Vec<[f64; 2]>,
    pub volume: Vec<f64>,
    pub mass: Vec<f64>,
    /// Background cell holding the particle.
    pub cell: Vec<u32>,
    /// Natural coordinates within that cell.
    pub xi: Vec<[f64; 2]>,
    /// Index of the material (the case's material list).
    pub material: Vec<u16>,
    pub velocity: Vec<[f64; 2]>,
    /// Cauchy stress xx, yy, xy, zz (tension positive).
    pub stress: Vec<[f64; STRESS]>,
    /// Total strain xx, yy, xy (engineering shear gamma_xy).
    pub strain: Vec<[f64; 3]>,
    /// Seed index: the solver keeps particles in cell order, output writes
    /// them in this order.
    pub id: Vec<u32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn with_capacity(n: usize) -> Self {
        Particles {
            x: Vec::with_capacity(n),
            volume: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            cell: Vec::with_capacity(n),
            xi: Vec::with_capacity(n),
            material: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            stress: Vec::with_capacity(n),
            strain: Vec::with_capacity(n),
            id: Vec::with_capacity(n),
        }
    }

    /// Add a particle at rest, unstressed.
    pub fn push(
        &mut self,
        x: [f64; 2],
        volume: f64,
        mass: f64,
        cell: u32,
        xi: [f64; 2],
        material: u16,
    ) {
        self.x.push(x);
        self.volume.push(volume);
        self.mass.push(mass);
        self.cell.push(cell);
        self.xi.push(xi);
        self.material.push(material);
        self.velocity.push([0.0; 2]);
        self.stress.push([0.0; STRESS]);
        self.strain.push([0.0; 3]);
        self.id.push(self.id.len() as u32);
    }

    /// Become a copy of `other`, reusing the arrays' storage (a load step's
    /// snapshot, taken every step, allocates nothing once warm).
    pub fn copy_from(&mut self, other: &Particles) {
        // destructured, so that a new field cannot be forgotten here
        let Particles {
            x,
            volume,
            mass,
            cell,
            xi,
            material,
            velocity,
            stress,
            strain,
            id,
        } = other;
        self.x.clone_from(x);
        self.volume.clone_from(volume);
        self.mass.clone_from(mass);
        self.cell.clone_from(cell);
        self.xi.clone_from(xi);
        self.material.clone_from(material);
        self.velocity.clone_from(velocity);
        self.stress.clone_from(stress);
        self.strain.clone_from(strain);
        self.id.clone_from(id);
    }

    /// Index of each seed index in the arrays, if the order is not the seed
    /// order.
    pub fn seed_order(&self) -> Option<Vec<u32>> {
        if self.id.iter().enumerate().all(|(k, &i)| k == i as usize) {
            return None;
        }
        let mut at = vec![0u32; self.len()];
        for (k, &i) in self.id.iter().enumerate() {
            at[i as usize] = k as u32;
        }
        Some(at)
    }
}
