//! The material table and the symmetric n×n table of per-pair contact laws (SPEC §2–3).
//!
//! Walls and other geometry have a material from the same table; the particle–geometry law is
//! the pair (particle material, wall material), evaluated with R* = Rᵢ, m* = mᵢ.

use crate::error::{positive, DemError};
use tilth_contact::{Interaction, Material, PairLaw};

/// Materials and the contact law of every (unordered) pair of them.
#[derive(Clone, Debug)]
pub struct MaterialTable {
    materials: Vec<Material>,
    interactions: Vec<Interaction>,
    laws: Vec<PairLaw>,
}

impl MaterialTable {
    /// Builds the table. `interactions` must name every unordered pair `(a, b)` of material
    /// indices exactly once (order within the pair does not matter).
    pub fn new(
        materials: &[Material],
        interactions: &[((usize, usize), Interaction)],
    ) -> Result<Self, DemError> {
        let n = materials.len();
        if n == 0 {
            return Err(DemError::Invalid(
                "the material table is empty: give at least one material".into(),
            ));
        }
        if n > u16::MAX as usize {
            return Err(DemError::out_of_range(
                "materials.len",
                n as f64,
                format!("[1, {}]", u16::MAX),
            ));
        }
        for (k, m) in materials.iter().enumerate() {
            positive(&format!("materials[{k}].density"), m.density)?;
            positive(&format!("materials[{k}].shear_modulus"), m.shear_modulus)?;
            if !(m.poisson > -1.0 && m.poisson < 0.5) {
                return Err(DemError::out_of_range(
                    format!("materials[{k}].poisson"),
                    m.poisson,
                    "(-1, 0.5)",
                ));
            }
        }
        let mut slot: Vec<Option<Interaction>> = vec![None; n * n];
        for &((a, b), inter) in interactions {
            if a >= n || b >= n {
                return Err(DemError::Invalid(format!(
                    "interaction ({a}, {b}) names a material outside 0..{n}"
                )));
            }
            if slot[a * n + b].is_some() {
                return Err(DemError::Invalid(format!(
                    "interaction ({a}, {b}) is given twice"
                )));
            }
            slot[a * n + b] = Some(inter);
            slot[b * n + a] = Some(inter);
        }
        let mut laws = Vec::with_capacity(n * n);
        let mut inters = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                let inter = slot[a * n + b].ok_or_else(|| {
                    DemError::Invalid(format!(
                        "no interaction is given for the material pair ({a}, {b})"
                    ))
                })?;
                laws.push(PairLaw::new(&materials[a], &materials[b], &inter)?);
                inters.push(inter);
            }
        }
        Ok(MaterialTable {
            materials: materials.to_vec(),
            interactions: inters,
            laws,
        })
    }

    /// A table of one material interacting with itself.
    pub fn single(material: Material, interaction: Interaction) -> Result<Self, DemError> {
        Self::new(&[material], &[((0, 0), interaction)])
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True when the table has no materials (never, once built).
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// Material `k`.
    pub fn material(&self, k: usize) -> &Material {
        &self.materials[k]
    }

    /// The interaction of materials `a` and `b`.
    pub fn interaction(&self, a: usize, b: usize) -> &Interaction {
        &self.interactions[a * self.materials.len() + b]
    }

    /// The precomputed law of materials `a` and `b` (symmetric).
    #[inline]
    pub fn law(&self, a: usize, b: usize) -> &PairLaw {
        &self.laws[a * self.materials.len() + b]
    }

    /// All laws, row-major n×n.
    #[inline]
    pub(crate) fn laws(&self) -> &[PairLaw] {
        &self.laws
    }
}
