use dualrub_core::newton::NewtonSystem;
use dualrub_core::*;
fn main() {
    let model = RotorModel::reference();
    let mut ws = Box::new(Workspace64::new());
    let w: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1100.0);
    ws.prepare(&model, w).unwrap();
    ws.set_linear_guess();
    let mut u: Vec<f64> = ws.condensed().to_vec();
    let n = u.len();
    let mut g = vec![0.0; n];
    let mut j = vec![0.0; n * n];
    let mut piv = vec![0usize; n];
    for it in 0..30 {
        let mut sys = ws.condensed_system();
        sys.residual_jacobian(&u, &mut g, &mut j);
        let cp = sys.contact_points();
        let r = g.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        dualrub_core::lu::factor(&mut j, n, &mut piv).unwrap();
        let mut dx: Vec<f64> = g.iter().map(|v| -v).collect();
        dualrub_core::lu::solve(&j, n, &piv, &mut dx);
        let dn = dx.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let mut t = 1.0;
        let mut tn;
        loop {
            let tr: Vec<f64> = u.iter().zip(&dx).map(|(a, b)| a + t * b).collect();
            sys.residual(&tr, &mut g);
            tn = g.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            if tn
                <= r * std::env::var("LSF")
                    .map(|s| s.parse::<f64>().unwrap())
                    .unwrap_or(1.0)
                || t < 1e-3
            {
                u = tr;
                break;
            }
            t *= 0.5;
        }
        println!("it {it} |g| {r:.3e} |dx| {dn:.3e} t {t} -> {tn:.3e} contact {cp}");
        if t * dn < 1e-15 {
            break;
        }
    }
}
