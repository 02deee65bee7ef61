//! The state layout, in one place: y = [θ, θ̇, l_m,1..l_m,M, a_1..a_M] (Mohammed (2017),
//! eqs. 4.4-4.6 for M = 1 and 4.17-4.21 for M = 2). Every other module indexes the state through
//! these.

/// Index of θ (rad, positive forward) in the state.
pub const THETA: usize = 0;
/// Index of θ̇ (rad/s) in the state.
pub const OMEGA: usize = 1;
/// Index of muscle i's fibre length l_m,i (m) in a state with M muscles.
pub const fn fiber<const M: usize>(i: usize) -> usize {
    2 + i
}
/// Index of muscle i's activation a_i (in [0, 1]) in a state with M muscles.
pub const fn act<const M: usize>(i: usize) -> usize {
    2 + M + i
}
/// The state-layout slices `(name, start, end)` of a model with M muscles, end exclusive:
/// θ, θ̇, the fibre lengths and the activations.
pub const fn state_slices<const M: usize>() -> [(&'static str, usize, usize); 4] {
    [
        ("theta", THETA, THETA + 1),
        ("omega", OMEGA, OMEGA + 1),
        ("fiber", fiber::<M>(0), fiber::<M>(M)),
        ("activation", act::<M>(0), act::<M>(M)),
    ]
}
