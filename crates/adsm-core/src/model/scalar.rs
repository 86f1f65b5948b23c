//! The scalar the model is generic over.

use num_dual::DualNum;

/// Scalar type of the model: `f64` or a num-dual number over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}
