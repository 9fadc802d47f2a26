//! Small linear-algebra vocabulary shared by every layer: 3-vectors, 3×3 matrices and the
//! symmetric tensor type used for stresses and strain rates.

mod sym_tensor;

pub use sym_tensor::SymTensor3;

/// A 3-vector of `f64` (positions in m, velocities in m/s, area vectors in m²).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A general 3×3 matrix of `f64` (velocity gradients in 1/s, the moment matrix M).
pub type Mat3 = nalgebra::Matrix3<f64>;

/// Outer product `a ⊗ b`, `(a ⊗ b)_{αβ} = a_α b_β`.
#[inline]
pub fn outer(a: &Vec3, b: &Vec3) -> Mat3 {
    a * b.transpose()
}
