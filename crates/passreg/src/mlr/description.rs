//! What MLR and the modified MLR are and can do, as data ([`MethodDescription`]), and
//! their [`Method`]s.

use crate::estimator::{Capabilities, Method, MethodDescription};

/// What both MLRs can do: they start from `β = 0`, have no cost, stop on ε, take the
/// reference point of a unit from the primary pair, have a robust form, and no motion
/// model or bias prior; only the modified MLR replaces a pair in the blind spot (γ_min).
const MLR_CAPABILITIES: Capabilities = Capabilities {
    uses_start: false,
    has_cost: false,
    stopping_threshold: true,
    primary_pair: true,
    min_crossing: false,
    motion: false,
    robust: true,
    bias_prior: false,
};

/// MLR (Okello and Ristic, math.md §4).
pub static MLR: MethodDescription = MethodDescription {
    name: "mlr",
    label: "MLR",
    summary: "Okello–Ristic MLR: reference point from the primary pair, pseudo-ranges",
    math_section: "§4",
    default_max_iterations: super::DEFAULT_MAX_ITERATIONS,
    capabilities: MLR_CAPABILITIES,
};

/// The modified MLR (the paper's contribution, math.md §5).
pub static MMLR: MethodDescription = MethodDescription {
    name: "mmlr",
    label: "modified MLR",
    summary: "the paper's modified MLR: a substitute pair where the primary pair is in the \
              blind spot",
    math_section: "§5",
    default_max_iterations: super::DEFAULT_MAX_ITERATIONS,
    capabilities: Capabilities {
        min_crossing: true,
        ..MLR_CAPABILITIES
    },
};

impl Method {
    /// Okello–Ristic maximum likelihood registration (math.md §4).
    #[allow(non_upper_case_globals)] // spelled as the enum variant it used to be
    pub const Mlr: Method = Method::new(&MLR);

    /// The paper's modified MLR with blind-spot substitution (math.md §5).
    #[allow(non_upper_case_globals)] // spelled as the enum variant it used to be
    pub const Mmlr: Method = Method::new(&MMLR);
}
