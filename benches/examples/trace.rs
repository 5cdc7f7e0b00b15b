//! Prints the residual norm at every residual / Jacobian evaluation of one
//! Newton solve from the linear guess (where the factorisations go):
//! `cargo run --release -p dualrub-benches --example trace -- 1100`.

use dualrub_core::newton::{self, NewtonBuffers, NewtonSystem};
use dualrub_core::{NewtonOptions, RotorModel, Workspace64};
struct Count<'a, S: NewtonSystem<Scalar = f64>> {
    s: &'a mut S,
    r: usize,
    j: usize,
}
impl<S: NewtonSystem<Scalar = f64>> NewtonSystem for Count<'_, S> {
    type Scalar = f64;
    fn len(&self) -> usize {
        self.s.len()
    }
    fn residual(&mut self, x: &[f64], g: &mut [f64]) {
        self.r += 1;
        self.s.residual(x, g);
        eprintln!(
            "  res |g|={:.3e}",
            g.iter().fold(0f64, |a, b| a.max(b.abs()))
        );
    }
    fn residual_jacobian(&mut self, x: &[f64], g: &mut [f64], j: &mut [f64]) {
        self.j += 1;
        self.s.residual_jacobian(x, g, j);
        eprintln!("JAC |g|={:.3e}", g.iter().fold(0f64, |a, b| a.max(b.abs())));
    }
}
fn main() {
    let model = RotorModel::reference();
    let w: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1100.0);
    let mut ws = Box::new(Workspace64::new());
    ws.prepare(&model, w).unwrap();
    ws.set_linear_guess();
    let mut u = ws.condensed().to_vec();
    let n = u.len();
    let (mut g, mut dx, mut tr, mut jac, mut piv) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n * n],
        vec![0usize; n],
    );
    let opts = NewtonOptions::default_for::<f64>();
    let mut sys = ws.condensed_system();
    let mut c = Count {
        s: &mut sys,
        r: 0,
        j: 0,
    };
    let rep = newton::solve(
        &mut c,
        &mut u,
        NewtonBuffers {
            g: &mut g,
            dx: &mut dx,
            trial: &mut tr,
            jac: &mut jac,
            piv: &mut piv,
        },
        &opts,
    );
    eprintln!("{:?} res {} jac {}", rep, c.r, c.j);
}
