//! Passes over the nuisance blocks in fixed chunks, sequentially or on rayon's pool, with
//! the chunk sums added in chunk order (the numbers do not depend on the number of
//! threads), and the one dispatch to the kernels compiled for fused multiply–add.

use rayon::prelude::*;

use super::fma::cpu_has_fma;
use crate::nuisance::block::{Flags, NuisanceBlocks, RowOf, Sums, Trial};

/// One chunk's buffers and sums.
pub(crate) struct Chunk<B: NuisanceBlocks> {
    /// The block kind's buffers.
    pub work: B::Work,
    /// What the chunk adds to the reduced system.
    pub sums: Sums,
}

/// Cost and predicted reduction of one pass, summed in chunk order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Totals {
    /// `Σ w r²`.
    pub cost: f64,
    /// Predicted reduction of the position part.
    pub pred: f64,
}

/// What a pass does to each block.
enum Op<'a, R> {
    /// [`NuisanceBlocks::settle`] in place.
    Settle { rows: &'a [R], reduce: bool },
    /// [`NuisanceBlocks::trial`] from the current blocks into the output blocks.
    Trial(&'a Trial<'a, R>),
}

/// Runs passes of one block kind over its blocks.
pub(crate) struct Evaluator<'b, B: NuisanceBlocks> {
    blocks: &'b B,
    chunks: Vec<Chunk<B>>,
    /// Spread the chunks over rayon's pool.
    pub parallel: bool,
    /// Run the kernels compiled for fused multiply–add ([`cpu_has_fma`]).
    fused: bool,
    /// What evaluations store (set by the solver).
    pub flags: Flags,
}

impl<'b, B: NuisanceBlocks> Evaluator<'b, B> {
    /// An evaluator for `states`, the blocks of one estimate, with `n` sensors.
    pub fn new(blocks: &'b B, states: &[B::State], n: usize, parallel: bool) -> Self {
        Evaluator {
            blocks,
            chunks: states
                .chunks(B::CHUNK)
                .map(|c| Chunk {
                    work: blocks.work(c),
                    sums: Sums::new(n),
                })
                .collect(),
            parallel,
            fused: cpu_has_fma(),
            flags: Flags::default(),
        }
    }

    /// The block kind.
    pub fn blocks(&self) -> &'b B {
        self.blocks
    }

    /// Settles every block in place at the biases of `rows` (see
    /// [`NuisanceBlocks::settle`]).
    pub fn settle_all(&mut self, states: &mut [B::State], rows: &[RowOf<B>], reduce: bool) {
        self.run_op(&Op::Settle { rows, reduce }, states, &mut []);
    }

    /// Takes the trial step of `trial` from `cur` into `out` (see [`NuisanceBlocks::trial`]).
    pub fn trial_all(
        &mut self,
        cur: &mut [B::State],
        out: &mut [B::State],
        trial: &Trial<'_, RowOf<B>>,
    ) {
        self.run_op(&Op::Trial(trial), cur, out);
    }

    /// The reduced system with Marquardt damping `λ` of every block, into the chunk sums.
    pub fn reduce_damped_all(&mut self, states: &mut [B::State], lambda: f64) {
        let blocks = self.blocks;
        self.for_chunks(states, &mut [], |cur, _, c| {
            for st in cur.iter() {
                blocks.reduce_damped(st, lambda, &mut c.work, &mut c.sums);
            }
        });
    }

    /// The Gauss–Newton reduced information of every block, into the chunk sums' `s`.
    pub fn information_all(&mut self, states: &mut [B::State]) {
        let blocks = self.blocks;
        self.for_chunks(states, &mut [], |cur, _, c| {
            for st in cur.iter() {
                blocks.information(st, &mut c.work, &mut c.sums);
            }
        });
    }

    /// Sums the chunks in chunk order: `s`/`rhs` (when `with_system`) and `gb` into the
    /// given buffers (overwritten); cost and predicted reduction returned.
    pub fn sum(&self, s: &mut [f64], rhs: &mut [f64], gb: &mut [f64], with_system: bool) -> Totals {
        let mut t = Totals {
            cost: 0.0,
            pred: 0.0,
        };
        if with_system {
            s.fill(0.0);
            rhs.fill(0.0);
        }
        gb.fill(0.0);
        for c in &self.chunks {
            let p = &c.sums;
            t.cost += p.cost;
            t.pred += p.pred;
            if with_system {
                for (a, b) in s.iter_mut().zip(&p.s) {
                    *a += b;
                }
                for (a, b) in rhs.iter_mut().zip(&p.rhs) {
                    *a += b;
                }
            }
            for (a, b) in gb.iter_mut().zip(&p.gb) {
                *a += b;
            }
        }
        t
    }

    /// Sums the chunks' Fisher information in chunk order into `out` (overwritten).
    pub fn sum_fisher(&self, out: &mut [f64]) {
        out.fill(0.0);
        for c in &self.chunks {
            for (a, b) in out.iter_mut().zip(&c.sums.fisher) {
                *a += b;
            }
        }
    }

    fn run_op(&mut self, op: &Op<'_, RowOf<B>>, cur: &mut [B::State], out: &mut [B::State]) {
        let (blocks, flags, fused) = (self.blocks, self.flags, self.fused);
        self.for_chunks(cur, out, |cur, out, c| {
            if fused {
                run_fused(blocks, op, flags, cur, out, c);
            } else {
                run_chunk::<B, false>(blocks, op, flags, cur, out, c);
            }
        });
    }

    /// Runs `f` on every chunk of `cur` (and of `out`, when it is not empty) with the
    /// chunk's buffers, its sums cleared first.
    fn for_chunks<F>(&mut self, cur: &mut [B::State], out: &mut [B::State], f: F)
    where
        F: Fn(&mut [B::State], &mut [B::State], &mut Chunk<B>) + Sync + Send,
    {
        let k = B::CHUNK;
        type Slices<'s, S> = (&'s mut [S], &'s mut [S]);
        let go = |(c, (cur, out)): (&mut Chunk<B>, Slices<'_, B::State>)| {
            c.sums.clear();
            f(cur, out, c)
        };
        let no_out = out.is_empty();
        match (self.parallel, no_out) {
            (true, true) => self
                .chunks
                .par_iter_mut()
                .zip(cur.par_chunks_mut(k).map(|c| (c, &mut [][..])))
                .for_each(go),
            (true, false) => self
                .chunks
                .par_iter_mut()
                .zip(cur.par_chunks_mut(k).zip(out.par_chunks_mut(k)))
                .for_each(go),
            (false, true) => self
                .chunks
                .iter_mut()
                .zip(cur.chunks_mut(k).map(|c| (c, &mut [][..])))
                .for_each(go),
            (false, false) => self
                .chunks
                .iter_mut()
                .zip(cur.chunks_mut(k).zip(out.chunks_mut(k)))
                .for_each(go),
        }
    }
}

/// One pass of `op` over one chunk, with (`F`) or without fused multiply–add.
#[inline(always)]
fn run_chunk<B: NuisanceBlocks, const F: bool>(
    blocks: &B,
    op: &Op<'_, RowOf<B>>,
    flags: Flags,
    cur: &mut [B::State],
    out: &mut [B::State],
    c: &mut Chunk<B>,
) {
    match *op {
        Op::Settle { rows, reduce } => {
            for st in cur.iter_mut() {
                blocks.settle::<F>(st, rows, flags, reduce, &mut c.work, &mut c.sums);
            }
        }
        Op::Trial(trial) => {
            for (st, o) in cur.iter().zip(out.iter_mut()) {
                blocks.trial::<F>(st, o, trial, flags, &mut c.work, &mut c.sums);
            }
        }
    }
}

/// [`run_chunk`] with fused multiply–add: on x86-64 compiled for the FMA instruction
/// (called only when the CPU has it, [`cpu_has_fma`]), elsewhere (AArch64, where FMA is
/// part of the base architecture) the plain generic code. The one place where the fused
/// kernels are entered.
#[allow(unsafe_code)]
fn run_fused<B: NuisanceBlocks>(
    blocks: &B,
    op: &Op<'_, RowOf<B>>,
    flags: Flags,
    cur: &mut [B::State],
    out: &mut [B::State],
    c: &mut Chunk<B>,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "fma")]
        fn go<B: NuisanceBlocks>(
            blocks: &B,
            op: &Op<'_, RowOf<B>>,
            flags: Flags,
            cur: &mut [B::State],
            out: &mut [B::State],
            c: &mut Chunk<B>,
        ) {
            run_chunk::<B, true>(blocks, op, flags, cur, out, c)
        }
        // SAFETY: `Evaluator::fused` is set only by `cpu_has_fma`, after
        // `is_x86_feature_detected!("fma")` found the instruction on this CPU.
        unsafe { go(blocks, op, flags, cur, out, c) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    run_chunk::<B, true>(blocks, op, flags, cur, out, c)
}
