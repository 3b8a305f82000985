//! MLR (Okello–Ristic, math.md §4) and the modified MLR with blind-spot substitution
//! (math.md §5).
