//! The kernels, the starts and the two-stage decision of exact ML.

use super::*;

/// `U` and `g_x` of a unit are the Gauss–Newton quantities of the cost:
/// `∂J/∂x = −2 g_x` by finite differences, and `U = JᵀWJ` with `J` from finite differences.
#[test]
fn unit_gradient_matches_finite_differences() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets()[..1], 1.0, 5, |_, _, _| true);
    let blocks = UnitPositions::new(&s, &m, false);
    let beta = [0.01, -0.02, 0.03];
    let x0 = paper_point(1) + Point::new(3.0, -2.0);
    let mut st = UnitState {
        unit: 0,
        x: x0,
        ..Default::default()
    };
    let gb = settle_one::<false>(&blocks, &mut st, &rows_at(&blocks, &beta), false)
        .0
        .gb;
    let cost_at = |x: Point, b: &[f64]| {
        let mut t = UnitState {
            unit: 0,
            x,
            ..Default::default()
        };
        settle_one::<false>(&blocks, &mut t, &rows_at(&blocks, b), false)
            .0
            .cost
    };
    let h = 1e-5;
    for d in 0..2 {
        let mut e = Point::zeros();
        e[d] = h;
        let fd = (cost_at(x0 + e, &beta) - cost_at(x0 - e, &beta)) / (2.0 * h);
        assert!(
            (fd + 2.0 * st.g[d]).abs() < 1e-6 * (1.0 + fd.abs()),
            "{fd} vs {}",
            st.g[d]
        );
    }
    for i in 0..3 {
        let mut bp = beta;
        let mut bm = beta;
        bp[i] += h;
        bm[i] -= h;
        let fd = (cost_at(x0, &bp) - cost_at(x0, &bm)) / (2.0 * h);
        assert!((fd + 2.0 * gb[i]).abs() < 1e-6 * (1.0 + fd.abs()));
    }
    // U from finite-difference bearing Jacobians.
    let mut u = [0.0; 3];
    for sen in &s {
        let jx = (azimuth(&sen.position, &(x0 + Point::new(h, 0.0)))
            - azimuth(&sen.position, &(x0 - Point::new(h, 0.0))))
            / (2.0 * h);
        let jy = (azimuth(&sen.position, &(x0 + Point::new(0.0, h)))
            - azimuth(&sen.position, &(x0 - Point::new(0.0, h))))
            / (2.0 * h);
        let w = 1.0 / (sen.sigma_rad * sen.sigma_rad);
        u[0] += w * jx * jx;
        u[1] += w * jx * jy;
        u[2] += w * jy * jy;
    }
    for j in 0..3 {
        assert!((u[j] - st.u[j]).abs() < 1e-6 * u[0].abs().max(u[2].abs()));
    }
}

#[test]
fn start_uses_widest_pair_in_front_of_both_sensors() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets(), 0.0, 1, |_, _, _| true);
    let blocks = UnitPositions::new(&s, &m, false);
    let mut dirs = vec![Vector2::zeros(); 3];
    for u in 0..m.n_units() {
        let got = blocks.start_of(u as u32, &mut dirs);
        let unit = m.unit(u);
        let mut best: Option<(f64, Point)> = None;
        for a in 0..3 {
            for b in a + 1..3 {
                if let Ok(t) = crate::geometry::classify_pair(
                    &s[a].position,
                    unit.azimuth_rad[a],
                    &s[b].position,
                    unit.azimuth_rad[b],
                    0.0,
                ) && best.is_none_or(|(q, _)| t.sin_crossing.abs() > q)
                {
                    best = Some((t.sin_crossing.abs(), t.point));
                }
            }
        }
        match (got, best) {
            (Some(g), Some((_, p))) => assert!((g - p).norm() < 1e-9),
            (None, None) => {}
            other => panic!("unit {u}: {other:?}"),
        }
    }
}

/// The residual from sines and cosines equals the wrapped difference of angles, on both
/// branches (series and `atan2`), including across ±π.
#[test]
fn residual_identity_matches_wrapped_difference() {
    // Plain and fused arithmetic.
    for residual in [residual::<false>, residual::<true>] {
        residual_identity_with(residual);
    }
}

fn residual_identity_with(residual: fn(f64, f64, (f64, f64), f64, f64) -> f64) {
    let mut worst: f64 = 0.0;
    for &z in &[0.3, -2.9, 3.1, -std::f64::consts::PI + 1e-4, 1.0e-3, 2.0] {
        for &b in &[0.0, 0.12, -0.12, 0.5, -3.0] {
            for k in 0..64 {
                let th = -3.2 + 0.1 * k as f64;
                let rho = 1.0 + k as f64;
                let (dx, dy) = (rho * th.sin(), rho * th.cos());
                let want = wrap_pi(z - b - dx.atan2(dy));
                let (sz, cz) = z.sin_cos();
                let got = residual(sz, cz, (b.cos(), b.sin()), dx, dy);
                assert!(got > -std::f64::consts::PI && got <= std::f64::consts::PI);
                worst = worst.max(wrap_pi(got - want).abs());
            }
        }
    }
    assert!(worst < 1e-14, "{worst}");
    // The series branch up to its limit.
    for &t in &[0.1f64, -0.1, 0.0999, 1e-9, 0.0] {
        let r = residual(0.0, 1.0, (1.0, 0.0), -t, 1.0);
        assert!((r - t.atan()).abs() <= 2e-17, "{t}: {r} vs {}", t.atan());
    }
    // The table of eighths, |t| up to 1, at and around every switch point.
    for k in -200_000..=200_000 {
        let t = k as f64 * 5e-6;
        for t in [t, t + 1.0 / 16.0, t - 1.0 / 16.0] {
            let t = t.clamp(-1.0, 1.0);
            let r = residual(0.0, 1.0, (1.0, 0.0), -t, 1.0);
            assert!(
                (r - t.atan()).abs() <= 2.0 * f64::EPSILON * t.abs(),
                "{t}: {r} vs {}",
                t.atan()
            );
        }
    }
}

/// The kernel on stack arrays (units of 3, 4, 5 measurements) gives bit-identical cost,
/// gradients, position blocks, reduced system and Fisher information to the same kernel
/// on heap buffers (the path of larger units).
#[test]
fn stack_and_heap_kernels_match_bitwise() {
    let (s, m) = units_of_three_to_five();
    let blocks = UnitPositions::new(&s, &m, false);
    let beta: Vec<f64> = (0..5).map(|i| 0.01 * i as f64 - 0.02).collect();
    let rows = rows_at(&blocks, &beta);
    let mut sizes = std::collections::BTreeSet::new();
    for u in 0..m.n_units() {
        sizes.insert(m.unit(u).sensors.len());
        let x = paper_point(u as i64 + 1) + Point::new(2.0, -1.5);
        let mut a = UnitState {
            unit: u as u32,
            x,
            ..Default::default()
        };
        let mut b = a;
        let flags = Flags {
            newton: false,
            fisher: true,
            project: false,
        };
        let run = |st: &mut UnitState, heap: bool, fused: bool| {
            let mut work = blocks.work(std::slice::from_ref(st));
            let mut sums = Sums::new(5);
            match (heap, fused) {
                (false, false) => {
                    blocks.settle::<false>(st, &rows, flags, true, &mut work, &mut sums)
                }
                (true, false) => {
                    blocks.settle_on_heap::<false>(st, &rows, flags, true, &mut work, &mut sums)
                }
                (false, true) => {
                    blocks.settle::<true>(st, &rows, flags, true, &mut work, &mut sums)
                }
                (true, true) => {
                    blocks.settle_on_heap::<true>(st, &rows, flags, true, &mut work, &mut sums)
                }
            }
            (sums, work.t)
        };
        let (pa, ta) = run(&mut a, false, false);
        let (pb, tb) = run(&mut b, true, false);
        assert_eq!((a.u, a.g, a.ug), (b.u, b.g, b.ug));
        assert_eq!(ta, tb);
        assert_eq!(pa.cost.to_bits(), pb.cost.to_bits());
        assert_eq!(
            (&pa.s, &pa.rhs, &pa.gb, &pa.fisher),
            (&pb.s, &pb.rhs, &pb.gb, &pb.fisher)
        );
        // The same with fused multiply–add, which agrees with the plain kernels to rounding.
        let (mut c, mut d) = (b, b);
        let (pc, tc) = run(&mut c, false, true);
        let (pd, td) = run(&mut d, true, true);
        assert_eq!((c.u, c.g, c.ug), (d.u, d.g, d.ug));
        assert_eq!(tc, td);
        assert_eq!(pc.cost.to_bits(), pd.cost.to_bits());
        assert_eq!((&pc.s, &pc.rhs, &pc.gb), (&pd.s, &pd.rhs, &pd.gb));
        let close = |x: &[f64], y: &[f64]| {
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            x.iter().zip(y).all(|(x, y)| (x - y).abs() <= 1e-12 * scale)
        };
        assert!(close(&c.u, &a.u) && close(c.g.as_slice(), a.g.as_slice()));
        assert!(close(&[pc.cost], &[pa.cost]) && close(&pc.s, &pa.s) && close(&pc.gb, &pa.gb));
    }
    assert!([3, 4, 5].iter().all(|k| sizes.contains(k)), "{sizes:?}");
}

/// The unit sums against finite differences of the unit's cost `J(x) = Σ w r²`:
/// `∇J = −2 g_x` and `∇²J = 2 (U − Q)`, the Newton block.
#[test]
fn newton_block_is_the_hessian_of_the_unit_cost() {
    let sensors = paper_sensors();
    let table = SensorTable::new(&sensors);
    let beta: [f64; 3] = [0.01, -0.02, 0.015];
    let rows: Vec<Row> = (0..3)
        .map(|i| Row {
            x: table.x[i],
            y: table.y[i],
            w: table.w[i],
            cb: beta[i].cos(),
            sb: beta[i].sin(),
        })
        .collect();
    let truth = Point::new(160.0, -60.0);
    // Bearings with residuals of a few degrees, so that Q matters.
    let z: Vec<f64> = sensors
        .iter()
        .zip([0.05, -0.04, 0.07])
        .map(|(s, e)| azimuth(&s.position, &truth) + e)
        .collect();
    let sums = |x: &Point| {
        let mut acc = UnitSums::default();
        for (i, &zi) in z.iter().enumerate() {
            let (sz, cz) = zi.sin_cos();
            acc.add::<PlanarAzimuth, false>(&rows[i], (sz, cz), x);
        }
        acc
    };
    let cost = |x: &Point| sums(x).cost;
    let x = Point::new(158.0, -57.0);
    let acc = sums(&x);
    let h = 1e-3;
    let e = [Point::new(h, 0.0), Point::new(0.0, h)];
    for a in 0..2 {
        let grad = (cost(&(x + e[a])) - cost(&(x - e[a]))) / (2.0 * h);
        assert!(
            (grad + 2.0 * acc.g[a]).abs() < 1e-6 * grad.abs().max(1.0),
            "{grad}"
        );
        for b in 0..2 {
            let hess =
                (cost(&(x + e[a] + e[b])) - cost(&(x + e[a] - e[b])) - cost(&(x - e[a] + e[b]))
                    + cost(&(x - e[a] - e[b])))
                    / (4.0 * h * h);
            let [u11, u12, u22] = acc.u;
            let [q11, q12] = acc.q;
            let newton = [[u11 - q11, u12 - q12], [u12 - q12, u22 + q11]];
            let gn = [[u11, u12], [u12, u22]];
            assert!(
                (hess - 2.0 * newton[a][b]).abs() < 1e-5 * hess.abs().max(1.0),
                "({a}, {b}): finite differences {hess}, Newton {}, Gauss–Newton {}",
                2.0 * newton[a][b],
                2.0 * gn[a][b]
            );
        }
    }
}

/// The undamped back-substitution from the stored `t_i = U⁻¹ p_i` and `U⁻¹ g_x` equals the
/// one that recomputes the Jacobians, to rounding.
#[test]
fn stored_back_substitution_matches_recomputed() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets(), 1.0, 5, |_, k, i| {
        (k + i as i64) % 7 != 0
    });
    let blocks = UnitPositions::new(&s, &m, false);
    let mut cur: Vec<UnitState> = (0..m.n_units())
        .filter(|&u| m.unit(u).len() >= 3)
        .map(|u| UnitState {
            unit: u as u32,
            x: paper_point(m.unit_keys()[u].scan) + Point::new(1.5, -2.0),
            ..Default::default()
        })
        .collect();
    blocks.assign_offsets(&mut cur);
    let mut ev = Evaluator::new(&blocks, &cur, 3, false);
    let rows = blocks.rows();
    ev.settle_all(&mut cur, &rows, true);
    let dbeta = [0.01, -0.02, 0.005];
    let (mut a, mut b) = (cur.clone(), cur.clone());
    let trial = |stored| Trial {
        dbeta: &dbeta,
        rows: &rows,
        lambda: 0.0,
        reduce: false,
        stored,
    };
    let (mut zero, mut scratch) = (vec![0.0; 9], vec![0.0; 3]);
    let mut pred = |ev: &mut Evaluator<'_, UnitPositions<'_>>| {
        let mut gb = vec![0.0; 3];
        ev.sum(&mut zero, &mut scratch, &mut gb, false).pred
    };
    ev.trial_all(&mut cur, &mut a, &trial(true));
    let pred_stored = pred(&mut ev);
    ev.trial_all(&mut cur, &mut b, &trial(false));
    let pred_recomputed = pred(&mut ev);
    assert!((pred_stored - pred_recomputed).abs() < 1e-9 * pred_recomputed.abs());
    for ((a, b), c) in a.iter().zip(&b).zip(&cur) {
        let step = (b.x - c.x).norm();
        assert!(
            step > 1e-6 && (a.x - b.x).norm() < 1e-10 * step,
            "{} vs {}",
            a.x,
            b.x
        );
    }
}

/// The information kernel gives the same bits on stack and heap buffers, and agrees with
/// the information module's dense reduction to rounding.
#[test]
fn stack_and_heap_information_kernels_match_the_dense_formula() {
    let (s, m) = units_of_three_to_five();
    let blocks = UnitPositions::new(&s, &m, false);
    for u in 0..m.n_units() {
        let st = UnitState {
            unit: u as u32,
            x: paper_point(u as i64 + 1) + Point::new(2.0, -1.5),
            ..Default::default()
        };
        let (mut pa, mut pb) = (Sums::new(5), Sums::new(5));
        let mut work = blocks.work(std::slice::from_ref(&st));
        blocks.information(&st, &mut work, &mut pa);
        blocks.information_on_heap(&st, &mut pb);
        assert_eq!(pa.s, pb.s, "unit {u}");
        // And the dense formula of the information module.
        let mut dense = vec![0.0; 25];
        let sens = m.unit(u).sensors;
        let u_inv = crate::information::inverse_psd(crate::information::position_information(
            &blocks.table,
            &st.x,
            sens,
        ));
        let mut pairs = vec![(Vector2::zeros(), Vector2::zeros()); 5];
        crate::information::reduce_unit(
            &blocks.table,
            &st.x,
            sens,
            &u_inv,
            None,
            &mut dense,
            &mut [0.0; 5],
            &mut pairs,
        );
        let scale = dense.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (a, b) in pa.s.iter().zip(&dense) {
            assert!((a - b).abs() <= 1e-12 * scale, "unit {u}: {a} vs {b}");
        }
    }
}

/// Two stages only when the unreliable starts weigh: two narrow crossings far from the
/// sensors among many good starts do not, one unit next to a sensor does.
#[test]
fn two_stages_only_when_unreliable_starts_weigh() {
    let start = |kappa: f64, range_km: f64| {
        Some(Start {
            x: Point::zeros(),
            kappa,
            weight: 2.0 / (range_km * range_km),
        })
    };
    let mut starts: Vec<Option<Start>> = (0..10_000).map(|_| start(3.0, 150.0)).collect();
    assert!(!needs_two_stages(&starts));
    starts[17] = start(21.0, 150.0);
    starts[4711] = start(24.0, 120.0);
    starts.push(None);
    assert!(!needs_two_stages(&starts));
    // A unit 100 m from a sensor holds most of the information.
    starts[99] = start(80.0, 0.1);
    assert!(needs_two_stages(&starts));
    // Many moderately unreliable units far away also count.
    let mut many: Vec<Option<Start>> = (0..100).map(|_| start(3.0, 150.0)).collect();
    for s in many.iter_mut().take(10) {
        *s = start(30.0, 150.0);
    }
    assert!(needs_two_stages(&many));
}
