use dualrub_core::*;
fn main() {
    let model = RotorModel::reference();
    let mut ws = Box::new(Workspace64::new());
    let opts = NewtonOptions::default_for::<f64>();
    solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).unwrap();
    let what = std::env::args().nth(1).unwrap_or_default();
    for _ in 0..20 {
        match what.as_str() {
            "amp" => {
                std::hint::black_box(ws.amplitudes(64));
            }
            "solve" => {
                std::hint::black_box(solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).unwrap());
            }
            _ => {}
        }
    }
}
