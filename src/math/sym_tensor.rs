//! Symmetric second-order tensor in Voigt storage.
//!
//! Order `[xx, yy, zz, xy, yz, xz]`, **tensor** components (no engineering-shear factor 2),
//! so `double_dot` carries the factor 2 on the off-diagonal terms explicitly.

use super::Mat3;
use serde::{Deserialize, Serialize};

/// Symmetric 3×3 tensor `[xx, yy, zz, xy, yz, xz]` (tensor shear components).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SymTensor3(pub [f64; 6]);

impl SymTensor3 {
    /// The zero tensor.
    pub const ZERO: SymTensor3 = SymTensor3([0.0; 6]);

    /// Identity `I`.
    pub fn identity() -> Self {
        SymTensor3([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    }

    /// The Cauchy stress `σ = s − pI` of this deviator `s` under the pressure `p` (positive in
    /// compression).
    pub fn with_pressure(&self, p: f64) -> Self {
        let mut out = *self;
        for c in &mut out.0[..3] {
            *c -= p;
        }
        out
    }

    /// Symmetric part `½(A + Aᵀ)` of a general matrix.
    pub fn sym_of(a: &Mat3) -> Self {
        SymTensor3([
            a[(0, 0)],
            a[(1, 1)],
            a[(2, 2)],
            0.5 * (a[(0, 1)] + a[(1, 0)]),
            0.5 * (a[(1, 2)] + a[(2, 1)]),
            0.5 * (a[(0, 2)] + a[(2, 0)]),
        ])
    }

    /// Full matrix form.
    pub fn to_matrix(&self) -> Mat3 {
        let s = &self.0;
        Mat3::new(s[0], s[3], s[5], s[3], s[1], s[4], s[5], s[4], s[2])
    }

    /// Trace `tr A = A_xx + A_yy + A_zz`.
    #[inline]
    pub fn trace(&self) -> f64 {
        self.0[0] + self.0[1] + self.0[2]
    }

    /// Deviatoric part `dev A = A − ⅓ tr(A) I`.
    #[inline]
    pub fn dev(&self) -> Self {
        let m = self.trace() / 3.0;
        let s = &self.0;
        SymTensor3([s[0] - m, s[1] - m, s[2] - m, s[3], s[4], s[5]])
    }

    /// Double contraction `A : B = Σ A_αβ B_αβ` (off-diagonals counted twice).
    #[inline]
    pub fn double_dot(&self, o: &Self) -> f64 {
        let a = &self.0;
        let b = &o.0;
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
    }

    /// Frobenius norm `‖A‖ = √(A : A)`.
    #[inline]
    pub fn norm(&self) -> f64 {
        self.double_dot(self).sqrt()
    }

    /// Second invariant of the deviator, `J₂ = ½ s : s` with `s = dev A`.
    #[inline]
    pub fn j2(&self) -> f64 {
        let s = self.dev();
        0.5 * s.double_dot(&s)
    }

    /// Von Mises equivalent `σ_vm = √(3 J₂)`.
    #[inline]
    pub fn von_mises(&self) -> f64 {
        (3.0 * self.j2()).sqrt()
    }

    /// `A · k` scaled copy.
    #[inline]
    pub fn scale(&self, k: f64) -> Self {
        let s = &self.0;
        SymTensor3([s[0] * k, s[1] * k, s[2] * k, s[3] * k, s[4] * k, s[5] * k])
    }

    /// Component-wise sum.
    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        let (a, b) = (&self.0, &o.0);
        SymTensor3([a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5]])
    }

    /// `true` if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn von_mises_of_uniaxial_stress_is_the_stress() {
        let s = SymTensor3([250.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((s.von_mises() - 250.0).abs() < 1e-12);
    }

    #[test]
    fn von_mises_of_pure_shear_is_sqrt3_tau() {
        let s = SymTensor3([0.0, 0.0, 0.0, 10.0, 0.0, 0.0]);
        assert!((s.von_mises() - 10.0 * 3f64.sqrt()).abs() < 1e-12);
    }
}
