use dualrub_core::*;
fn main() {
    let model = RotorModel::reference();
    let mut ws = Box::new(Workspace64::new());
    let opts = NewtonOptions::default_for::<f64>();
    for w in [100.0, 500.0, 800.0, 880.0, 886.0, 900.0, 950.0, 1000.0, 1050.0, 1065.0, 1080.0, 1100.0, 1120.0, 1150.0, 1200.0, 1400.0] {
        let t = std::time::Instant::now();
        match solve(&model, &mut ws, w, Guess::Linear, &opts) {
            Ok(s) => println!("{w}: r_l {:.4e} r_h {:.4e} it {} res {:.2e} contact {} {:?}", s.r_l, s.r_h, s.newton.iterations, s.newton.residual_norm, s.contact_points, t.elapsed()),
            Err(e) => println!("{w}: {e}"),
        }
    }
}
