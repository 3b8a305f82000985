//! What exact ML is and can do, as data ([`MethodDescription`]), and its [`Method`].

use crate::estimator::{Capabilities, Method, MethodDescription};

/// Exact maximum likelihood (math.md §6): it starts from given biases, minimises a cost,
/// estimates with a motion model, has a robust form and takes a bias prior; no ε, primary pair or γ_min.
pub static DESCRIPTION: MethodDescription = MethodDescription {
    name: "ml",
    label: "exact ML",
    summary: "exact maximum likelihood over every position and bias (reaches the Cramér–Rao \
              bound)",
    math_section: "§6",
    default_max_iterations: super::DEFAULT_MAX_ITERATIONS,
    capabilities: Capabilities {
        uses_start: true,
        has_cost: true,
        stopping_threshold: false,
        primary_pair: false,
        min_crossing: false,
        motion: true,
        robust: true,
        bias_prior: true,
    },
};

impl Method {
    /// Exact maximum likelihood over all positions and biases (math.md §6).
    #[allow(non_upper_case_globals)] // spelled as the enum variant it used to be
    pub const Ml: Method = Method::new(&DESCRIPTION);
}
