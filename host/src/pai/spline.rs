//! Not-a-knot cubic spline interpolation on strictly increasing abscissae.
//!
//! A small implementation (no maintained crate offers not-a-knot splines on
//! non-uniform knots with an allocation-light API): the second derivatives
//! M₁ … M_{n−2} solve a tridiagonal system after the not-a-knot conditions
//! (continuous third derivative at the second and the second-to-last knot)
//! have eliminated M₀ and M_{n−1}. Fewer than four knots give the unique
//! interpolating polynomial (constant, line, parabola). Outside the knots the
//! end pieces are extended.

/// A cubic spline through `(x_i, y_i)`.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

/// Why a spline cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplineError {
    /// No knots, or `x` and `y` of different lengths.
    #[error("a spline needs at least one knot and as many x as y values")]
    Empty,
    /// The abscissae are not strictly increasing (or not finite).
    #[error("spline abscissae must be finite and strictly increasing (knot {index})")]
    NotIncreasing {
        /// The first offending knot.
        index: usize,
    },
}

impl CubicSpline {
    /// The not-a-knot spline through the knots (`x` strictly increasing).
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, SplineError> {
        let n = x.len();
        if n == 0 || y.len() != n {
            return Err(SplineError::Empty);
        }
        for i in 0..n {
            let bad = !x[i].is_finite() || !y[i].is_finite() || (i > 0 && x[i] <= x[i - 1]);
            if bad {
                return Err(SplineError::NotIncreasing { index: i });
            }
        }
        let mut m = vec![0.0; n];
        match n {
            1 | 2 => {}
            3 => {
                // The parabola: constant second derivative.
                let (h0, h1) = (x[1] - x[0], x[2] - x[1]);
                let d = 2.0 * ((y[2] - y[1]) / h1 - (y[1] - y[0]) / h0) / (h0 + h1);
                m.iter_mut().for_each(|v| *v = d);
            }
            _ => {
                let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
                let k = n - 2; // unknowns M_1 .. M_{n-2}
                let mut sub = vec![0.0; k];
                let mut diag = vec![0.0; k];
                let mut sup = vec![0.0; k];
                let mut rhs = vec![0.0; k];
                for r in 0..k {
                    let i = r + 1;
                    sub[r] = h[i - 1];
                    diag[r] = 2.0 * (h[i - 1] + h[i]);
                    sup[r] = h[i];
                    rhs[r] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
                }
                // Not-a-knot at the start: M0 = ((h0+h1) M1 − h0 M2) / h1.
                let (h0, h1) = (h[0], h[1]);
                diag[0] = (h0 + h1) * (h0 + 2.0 * h1) / h1;
                sup[0] = (h1 - h0) * (h1 + h0) / h1;
                sub[0] = 0.0;
                // Not-a-knot at the end: M_{n-1} = ((a+b) M_{n-2} − b M_{n-3}) / a.
                let (a, b) = (h[n - 3], h[n - 2]);
                sub[k - 1] = (a * a - b * b) / a;
                diag[k - 1] = (a + b) * (2.0 * a + b) / a;
                sup[k - 1] = 0.0;
                // Thomas algorithm.
                for r in 1..k {
                    let w = sub[r] / diag[r - 1];
                    diag[r] -= w * sup[r - 1];
                    rhs[r] -= w * rhs[r - 1];
                }
                let mut sol = vec![0.0; k];
                sol[k - 1] = rhs[k - 1] / diag[k - 1];
                for r in (0..k - 1).rev() {
                    sol[r] = (rhs[r] - sup[r] * sol[r + 1]) / diag[r];
                }
                m[1..n - 1].copy_from_slice(&sol);
                m[0] = ((h0 + h1) * m[1] - h0 * m[2]) / h1;
                m[n - 1] = ((a + b) * m[n - 2] - b * m[n - 3]) / a;
            }
        }
        Ok(CubicSpline { x, y, m })
    }

    /// The knots' abscissae.
    pub fn knots(&self) -> &[f64] {
        &self.x
    }

    /// The knots' values.
    pub fn values(&self) -> &[f64] {
        &self.y
    }

    /// The interval index `i` with `x_i ≤ t ≤ x_{i+1}` (clamped to the ends).
    fn interval(&self, t: f64) -> usize {
        let n = self.x.len();
        if n < 2 {
            return 0;
        }
        let p = self.x.partition_point(|&v| v <= t);
        p.clamp(1, n - 1) - 1
    }

    /// The spline's value at `t` (the end pieces are extended outside).
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        if n == 1 {
            return self.y[0];
        }
        let i = self.interval(t);
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        let h = x1 - x0;
        let (a, b) = (x1 - t, t - x0);
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        m0 * a * a * a / (6.0 * h)
            + m1 * b * b * b / (6.0 * h)
            + (self.y[i] / h - m0 * h / 6.0) * a
            + (self.y[i + 1] / h - m1 * h / 6.0) * b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_cubics_exactly() {
        // Not-a-knot splines reproduce any cubic, on any knots.
        let f = |x: f64| 1.0 - 2.0 * x + 0.5 * x * x - 0.3 * x * x * x;
        let x: Vec<f64> = vec![-1.0, -0.7, -0.1, 0.05, 0.6, 1.3, 2.0];
        let y: Vec<f64> = x.iter().map(|&v| f(v)).collect();
        let s = CubicSpline::new(x, y).unwrap();
        for k in 0..=300 {
            let t = -1.2 + 3.4 * k as f64 / 300.0;
            assert!((s.eval(t) - f(t)).abs() < 1e-11, "{t}");
        }
        // Four knots: still exact.
        let x = vec![0.0, 0.3, 1.0, 1.1];
        let y: Vec<f64> = x.iter().map(|&v| f(v)).collect();
        let s = CubicSpline::new(x, y).unwrap();
        assert!((s.eval(0.77) - f(0.77)).abs() < 1e-12);
    }

    #[test]
    fn few_knots_and_interpolation() {
        let s = CubicSpline::new(vec![1.0], vec![3.0]).unwrap();
        assert_eq!(s.eval(-5.0), 3.0);
        let s = CubicSpline::new(vec![0.0, 2.0], vec![1.0, 5.0]).unwrap();
        assert!((s.eval(0.5) - 2.0).abs() < 1e-15);
        let s = CubicSpline::new(vec![0.0, 1.0, 3.0], vec![0.0, 1.0, 9.0]).unwrap();
        assert!((s.eval(2.0) - 4.0).abs() < 1e-12);
        // Passes through every knot.
        let x: Vec<f64> = (0..20).map(|i| (i as f64).powf(1.3)).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        let s = CubicSpline::new(x.clone(), y.clone()).unwrap();
        for (a, b) in x.iter().zip(&y) {
            assert!((s.eval(*a) - b).abs() < 1e-12);
        }
    }

    #[test]
    fn converges_at_fourth_order() {
        let err = |n: usize| {
            let x: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64 * 3.0).collect();
            let y: Vec<f64> = x.iter().map(|v| v.exp().sin()).collect();
            let s = CubicSpline::new(x, y).unwrap();
            (0..1000)
                .map(|k| {
                    let t = 3.0 * k as f64 / 999.0;
                    (s.eval(t) - t.exp().sin()).abs()
                })
                .fold(0.0, f64::max)
        };
        let ratio = err(40) / err(80);
        assert!(ratio > 12.0, "ratio {ratio}");
    }

    #[test]
    fn rejects_bad_knots() {
        assert_eq!(CubicSpline::new(vec![], vec![]), Err(SplineError::Empty));
        assert_eq!(
            CubicSpline::new(vec![0.0, 0.0], vec![1.0, 2.0]),
            Err(SplineError::NotIncreasing { index: 1 })
        );
        assert!(CubicSpline::new(vec![0.0, f64::NAN], vec![1.0, 2.0]).is_err());
    }
}
