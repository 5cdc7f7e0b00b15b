//! Core benchmarks (issue: core MHBM): Newton solve at a contact speed,
//! residual + Jacobian evaluation of the condensed and the full system.
//!
//! Run: `cargo bench -p dualrub-benches --bench core_newton`

use criterion::{criterion_group, criterion_main, Criterion};
use dualrub_core::dft::SparseDft;
use dualrub_core::lu;
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{
    solve, Guess, NewtonOptions, Nh5, RotorModel, Workspace, Workspace32, Workspace64,
};
use std::hint::black_box;

const OMEGA: f64 = 1100.0;

fn newton_solve(c: &mut Criterion) {
    let model = RotorModel::reference();
    let mut ws = Box::new(Workspace64::new());
    let opts = NewtonOptions::default_for::<f64>();
    let sol = solve(&model, &mut ws, OMEGA, Guess::Linear, &opts).expect("solve");
    eprintln!(
        "f64 solve at {OMEGA} rad/s: {} Newton iterations, r_h = {:.6e} m, {} contact points",
        sol.newton.iterations, sol.r_h, sol.contact_points
    );
    c.bench_function("newton_solve_f64_nh5_n32_1100", |b| {
        b.iter(|| solve(&model, &mut ws, black_box(OMEGA), Guess::Linear, &opts).expect("solve"))
    });
    let mut ws32 = Box::new(Workspace32::new());
    let opts32 = NewtonOptions::default_for::<f32>();
    let sol = solve(&model, &mut ws32, OMEGA, Guess::Linear, &opts32).expect("solve f32");
    eprintln!(
        "f32 solve at {OMEGA} rad/s: {} Newton iterations",
        sol.newton.iterations
    );
    c.bench_function("newton_solve_f32_microfft_nh5_n32_1100", |b| {
        b.iter(|| {
            solve(&model, &mut ws32, black_box(OMEGA), Guess::Linear, &opts32).expect("solve")
        })
    });
}

fn residual_jacobian(c: &mut Criterion) {
    let model = RotorModel::reference();
    let mut ws = Box::new(Workspace64::new());
    let opts = NewtonOptions::default_for::<f64>();
    solve(&model, &mut ws, OMEGA, Guess::Linear, &opts).expect("solve");
    let u = ws.condensed().to_vec();
    let nq = u.len();
    // Full X recovered from the condensed solution.
    let nx = nq / 2;
    let mut x = vec![0.0; 8 * nx];
    let mut col = vec![0.0; nx];
    for dof in 0..8 {
        ws.recover_dof(dof, &mut col);
        for (coef, v) in col.iter().enumerate() {
            x[dualrub_core::layout::full_index(coef, dof)] = *v;
        }
    }
    let nf = x.len();
    let mut g = vec![0.0; nq];
    let mut jac = vec![0.0; nq * nq];
    let mut piv = vec![0usize; nf];
    c.bench_function("condensed_residual_jacobian_122", |b| {
        b.iter(|| {
            ws.condensed_system()
                .residual_jacobian(black_box(&u), &mut g, &mut jac)
        })
    });
    c.bench_function("condensed_newton_step_122", |b| {
        b.iter(|| {
            ws.condensed_system()
                .residual_jacobian(black_box(&u), &mut g, &mut jac);
            lu::factor(&mut jac, nq, &mut piv).expect("lu");
            lu::solve(&jac, nq, &piv, &mut g);
        })
    });
    let mut gf = vec![0.0; nf];
    let mut jf = vec![0.0; nf * nf];
    let (mut su, mut sf) = (vec![0.0; nq], vec![0.0; nq]);
    c.bench_function("full_residual_jacobian_488", |b| {
        b.iter(|| {
            ws.full_system(&model, &mut su, &mut sf).residual_jacobian(
                black_box(&x),
                &mut gf,
                &mut jf,
            )
        })
    });
    c.bench_function("full_newton_step_488", |b| {
        b.iter(|| {
            ws.full_system(&model, &mut su, &mut sf).residual_jacobian(
                black_box(&x),
                &mut gf,
                &mut jf,
            );
            lu::factor(&mut jf, nf, &mut piv).expect("lu");
            lu::solve(&jf, nf, &piv, &mut gf);
        })
    });
    let mut w64 = Box::new(Workspace::<SparseDft<f64>, Nh5, 64>::new());
    c.bench_function("newton_solve_f64_nh5_n64_1100", |b| {
        b.iter(|| solve(&model, &mut w64, black_box(OMEGA), Guess::Linear, &opts).expect("solve"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = newton_solve, residual_jacobian
}
criterion_main!(benches);
