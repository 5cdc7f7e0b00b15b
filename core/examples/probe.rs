use dualrub_core::newton::NewtonSystem;
use dualrub_core::*;
use std::time::Instant;
fn main() {
    let model = RotorModel::reference();
    let mut ws = Box::new(Workspace64::new());
    let opts = NewtonOptions::default_for::<f64>();
    let s = solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).unwrap();
    println!("{s:?}");
    let u: Vec<f64> = ws.condensed().to_vec();
    let n = u.len();
    let mut g = vec![0.0; n];
    let mut j = vec![0.0; n * n];
    let reps = 2000;
    let t = Instant::now();
    for _ in 0..reps {
        ws.condensed_system().residual(&u, &mut g);
    }
    println!("residual {:?}", t.elapsed() / reps);
    let t = Instant::now();
    for _ in 0..reps {
        ws.condensed_system().residual_jacobian(&u, &mut g, &mut j);
    }
    println!("res+jac {:?}", t.elapsed() / reps);
    let mut piv = vec![0usize; n];
    let t = Instant::now();
    for _ in 0..reps {
        let mut a = j.clone();
        dualrub_core::lu::factor(&mut a, n, &mut piv).unwrap();
    }
    println!("lu {:?}", t.elapsed() / reps);
    let t = Instant::now();
    for _ in 0..reps {
        ws.prepare(&model, 1100.0).unwrap();
    }
    println!("prepare {:?}", t.elapsed() / reps);
    let t = Instant::now();
    for _ in 0..reps {
        ws.amplitudes(64);
    }
    println!("amplitudes {:?}", t.elapsed() / reps);
    let t = Instant::now();
    for _ in 0..200 {
        solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).unwrap();
    }
    println!("solve {:?}", t.elapsed() / 200);
}
