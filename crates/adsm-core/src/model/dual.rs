//! The dual numbers of the generic path: one fixed width for every element of a
//! generic model (an element's variables, θ included, padded to [`N`]), so that the
//! equations are compiled once per derivative order.

/// Width of the generic path's dual numbers: the largest element of the family reads
/// 19 variables, 23 with θ (k, c, T, L_step) appended.
pub const N: usize = 24;

/// First-order dual number (Jacobians).
pub type D1 = num_dual::DualSVec64<N>;

/// Second-order dual number (Hessians).
pub type D2 = num_dual::Dual2SVec64<N>;
