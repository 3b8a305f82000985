//! Fused multiply–add: the kernels are compiled with and without it, and the fused ones run
//! where the CPU has the instruction (detected once per estimate; the dispatch is
//! `ml::evaluate::run_fused`).

/// `a · b + c`: with `F`, fused (one rounding, `f64::mul_add`), else a product and a sum.
/// The kernels are compiled both ways; the fused ones run where the CPU has the
/// instruction ([`cpu_has_fma`]), so that `mul_add` is one instruction and never a call
/// to a software routine. The two give the same optimum (to far below 1e-9°) but differ
/// in the last bits: a machine with and one without FMA do not agree bit for bit, while
/// one machine always gives the same numbers, on any number of threads.
#[inline(always)]
pub(crate) fn mul_add<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F { a.mul_add(b, c) } else { a * b + c }
}

/// Whether this CPU executes fused multiply–add in hardware (checked at run time on
/// x86-64; always on AArch64, where it is part of the base architecture).
pub(crate) fn cpu_has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(target_arch = "aarch64")]
    {
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        false
    }
}
