//! Four models as lanes ([`ModelLanes`]): each body and unit parameter a lane of [`F64x4`], so that
//! four envs' subjects, which differ when randomised, step together (`solve::advance_lanes`). The
//! residual and its Jacobians are the ones of `model::residual`, written once over [`Real`].
//!
//! Only the asymmetric Gaussian force-length curve (the default) has a lane form; a model with
//! another curve steps on the scalar path.

use nalgebra::{SMatrix, SVector};

use crate::lanes::{F64x4, LANES};
use crate::model::{residual, residual_jacobian_at, units_at, Model, ModelParts};
use crate::muscle::{AsymmetricGaussian, Branch, UnitCore};
use crate::solve::LaneSystem;

/// Four models with M muscles as lanes.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelLanes<const M: usize> {
    inertia: F64x4,
    gbar: F64x4,
    units: [UnitCore<F64x4, AsymmetricGaussian<F64x4>>; M],
}

impl<const M: usize> ModelLanes<M> {
    /// The lanes of four models; `None` unless every unit of every model uses the asymmetric
    /// Gaussian.
    pub fn new<const N: usize>(m: [&Model<M, N>; LANES]) -> Option<Self> {
        let mut units = Vec::with_capacity(M);
        for i in 0..M {
            units.push(UnitCore::lanes(m.map(|m| m.units[i].core()))?);
        }
        Some(ModelLanes {
            inertia: F64x4(m.map(|m| m.body.inertia)),
            gbar: F64x4(m.map(|m| m.body.gbar)),
            units: units.try_into().ok()?,
        })
    }

    /// Whether `m` has a lane form (every unit's curve the asymmetric Gaussian).
    pub fn supports<const N: usize>(m: &Model<M, N>) -> bool {
        m.units.iter().all(|u| {
            matches!(
                u.force_length,
                crate::muscle::ForceLength::AsymmetricGaussian { .. }
            )
        })
    }
}

impl<const M: usize> ModelParts<M> for ModelLanes<M> {
    type T = F64x4;
    type F = AsymmetricGaussian<F64x4>;
    #[inline(always)]
    fn inertia(&self) -> F64x4 {
        self.inertia
    }
    #[inline(always)]
    fn gbar(&self) -> F64x4 {
        self.gbar
    }
    #[inline(always)]
    fn unit(&self, i: usize) -> &UnitCore<F64x4, AsymmetricGaussian<F64x4>> {
        &self.units[i]
    }
}

impl<const M: usize, const N: usize> LaneSystem<N> for ModelLanes<M> {
    /// The excitations u and the disturbance torques T_d (N m), as lanes.
    type Input = (SVector<F64x4, M>, F64x4);

    #[inline(always)]
    fn residual(
        &self,
        k: &SVector<F64x4, N>,
        y: &SVector<F64x4, N>,
        (u, td): &Self::Input,
    ) -> SVector<F64x4, N> {
        residual(self, k, y, u, *td)
    }

    #[inline(always)]
    fn jacobian(
        &self,
        k: &SVector<F64x4, N>,
        y: &SVector<F64x4, N>,
        (u, td): &Self::Input,
    ) -> (SMatrix<F64x4, N, N>, SMatrix<F64x4, N, N>) {
        let ev = units_at(self, k, y);
        let r = residual_jacobian_at(self, &ev, k, y, u, *td, Branch::Auto);
        (r.f_k, r.f_y)
    }
}
