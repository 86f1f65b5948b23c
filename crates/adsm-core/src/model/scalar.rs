//! The scalar the model is generic over, and the parameter type beside it.

use num_dual::DualNum;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Scalar type of the model: `f64` or a num-dual number over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Type of the model's parameters (k, c, step length, step time): `f64` for every
/// solve, or the scalar itself where derivatives with respect to the parameters are
/// taken ([`crate::sensitivity`]). With `f64` the model's arithmetic is exactly the
/// arithmetic it had before the parameters became generic.
pub trait Param: Copy + From<f64> + Neg<Output = Self> {}
impl<T: Copy + From<f64> + Neg<Output = T>> Param for T {}

/// A [`Scalar`] that combines with parameters of type `P` (every scalar with `f64`,
/// and a dual number with itself).
pub trait ScalarOver<P>:
    Scalar
    + Add<P, Output = Self>
    + Sub<P, Output = Self>
    + Mul<P, Output = Self>
    + Div<P, Output = Self>
{
}
impl<D, P> ScalarOver<P> for D where
    D: Scalar + Add<P, Output = D> + Sub<P, Output = D> + Mul<P, Output = D> + Div<P, Output = D>
{
}
