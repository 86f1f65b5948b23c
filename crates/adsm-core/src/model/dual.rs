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

/// Width of the small second-order dual numbers: one node's term of a collocation
/// defect (a node state, the controls, T_DS and the free parameters: 11 for the ADSM's
/// double support).
pub const N_SMALL: usize = 12;

/// Second-order dual number of [`N_SMALL`] variables (the defects' node terms).
pub type D2Small = num_dual::Dual2SVec64<N_SMALL>;
