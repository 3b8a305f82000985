//! The Cramér–Rao lower bound of the biases with positions as nuisance parameters
//! (math.md §7).
