//! Exact maximum likelihood over all positions and biases: Levenberg–Marquardt with the
//! per-unit Schur complement (math.md §6).
