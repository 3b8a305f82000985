//! Scenarios: sensors and true trajectories, from TOML files or built in (`paper`).
