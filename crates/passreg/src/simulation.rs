//! Simulation of biased, noisy bearing measurements from a scenario (ChaCha8, seeded).
