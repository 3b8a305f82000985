//! The Monte Carlo engine: many simulated runs of a scenario, every chosen estimator on
//! the same measurements, statistics per method and sensor.
