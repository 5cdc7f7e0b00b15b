//! The check: the vertical cross-section of a band at the measured speed
//! ([`check`] → [`Verdict`]) and the band's speed range ([`omega_range`]).

use super::{BandSource, SamplePoint, SectorParams, SectorSource};
use core::fmt;

/// Where a measured amplitude lies relative to a band at the measured speed
/// (see the [module docs](super) for the geometry). Margins are metres of
/// amplitude, > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Verdict {
    /// Inside the band.
    Inside,
    /// Above every amplitude the band admits at this speed, by `margin` \[m\].
    Above {
        /// r − (highest admissible amplitude) \[m\].
        margin: f64,
    },
    /// Below every amplitude the band admits at this speed, by `margin` \[m\].
    Below {
        /// (lowest admissible amplitude) − r \[m\].
        margin: f64,
    },
    /// Between two branches of a multi-valued band (a gap in the admissible
    /// amplitudes at this speed).
    Between {
        /// r − (nearest admissible amplitude below r) \[m\].
        above: f64,
        /// (nearest admissible amplitude above r) − r \[m\].
        below: f64,
    },
    /// The band admits no amplitude at this speed.
    OutOfRange,
    /// ω1 or the amplitude is NaN or infinite.
    InvalidInput,
}

impl Verdict {
    /// Short machine-readable name: `inside`, `above`, `below`, `between`,
    /// `out_of_range`, `invalid_input`.
    pub const fn code(&self) -> &'static str {
        match self {
            Verdict::Inside => "inside",
            Verdict::Above { .. } => "above",
            Verdict::Below { .. } => "below",
            Verdict::Between { .. } => "between",
            Verdict::OutOfRange => "out_of_range",
            Verdict::InvalidInput => "invalid_input",
        }
    }

    /// The signed margin \[m\]: + for `Above`, − for `Below`, 0 otherwise
    /// (`Between`: the smaller distance, signed towards it).
    pub fn signed_margin(&self) -> f64 {
        match *self {
            Verdict::Above { margin } => margin,
            Verdict::Below { margin } => -margin,
            Verdict::Between { above, below } => {
                if above <= below {
                    above
                } else {
                    -below
                }
            }
            _ => 0.0,
        }
    }

    /// The two distances of any verdict, (`above`, `below`) \[m\]: how far r is
    /// above the nearest admissible amplitude below it, and below the
    /// nearest admissible amplitude above it; 0 where there is none
    /// (`Above { margin }` → (margin, 0), `Below { margin }` → (0, margin),
    /// `Between { above, below }` → (above, below), others → (0, 0)). The
    /// firmware prints these, so they are what the host compares.
    pub fn distances(&self) -> (f64, f64) {
        match *self {
            Verdict::Above { margin } => (margin, 0.0),
            Verdict::Below { margin } => (0.0, margin),
            Verdict::Between { above, below } => (above, below),
            _ => (0.0, 0.0),
        }
    }

    /// `true` for [`Verdict::Inside`].
    pub const fn is_inside(&self) -> bool {
        matches!(self, Verdict::Inside)
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Verdict::Inside => f.write_str("inside"),
            Verdict::Above { margin } => write!(f, "above by {margin:e} m"),
            Verdict::Below { margin } => write!(f, "below by {margin:e} m"),
            Verdict::Between { above, below } => write!(
                f,
                "between branches ({above:e} m above one, {below:e} m below the next)"
            ),
            Verdict::OutOfRange => f.write_str("out of range"),
            Verdict::InvalidInput => f.write_str("invalid input"),
        }
    }
}

/// Running result of one check.
struct Acc {
    r: f64,
    inside: bool,
    hit: bool,
    /// Smallest r − b over admissible intervals [a, b] with b < r.
    down: f64,
    /// Smallest a − r over admissible intervals with a > r.
    up: f64,
}

impl Acc {
    #[inline]
    fn add(&mut self, a: f64, b: f64) {
        self.hit = true;
        if a <= self.r && self.r <= b {
            self.inside = true;
        } else if b < self.r {
            let d = self.r - b;
            if d < self.down {
                self.down = d;
            }
        } else {
            let d = a - self.r;
            if d < self.up {
                self.up = d;
            }
        }
    }

    fn verdict(&self) -> Verdict {
        if self.inside {
            Verdict::Inside
        } else if !self.hit {
            Verdict::OutOfRange
        } else {
            match (self.down.is_finite(), self.up.is_finite()) {
                (true, true) => Verdict::Between {
                    above: self.down,
                    below: self.up,
                },
                (true, false) => Verdict::Above { margin: self.down },
                (false, true) => Verdict::Below { margin: self.up },
                // An interval was hit, so one side is finite.
                (false, false) => Verdict::OutOfRange,
            }
        }
    }
}

/// Cartesian vertices (scaled plane, relative to the origin) of one sample:
/// (x_lo, y_lo, x_hi, y_hi).
#[derive(Clone, Copy)]
struct Verts {
    xl: f64,
    yl: f64,
    xh: f64,
    yh: f64,
}

/// Below this, a sine or cosine of a stored angle is taken as exactly 0:
/// the stored ±π/2 and ±π are the doubles nearest to them, whose cosine
/// (sine) is ~6e-17 (1.2e-16), not 0. Snapping makes a band edge on the ray
/// α = ±π/2 exactly vertical at ω0 (e.g. a band that starts at 0 rad/s
/// answers at 0 rad/s) and one on α = 0, ±π exactly on r = r0; the vertex
/// moves by < 1e-15·ρ.
const SNAP: f64 = 1e-15;

#[inline]
fn sincos_snapped(alpha: f64) -> (f64, f64) {
    let (mut s, mut c) = libm::sincos(alpha);
    if libm::fabs(s) < SNAP {
        s = 0.0;
    }
    if libm::fabs(c) < SNAP {
        c = 0.0;
    }
    (s, c)
}

#[inline]
fn verts(q: &SamplePoint) -> Verts {
    let (s, c) = sincos_snapped(q.alpha);
    Verts {
        xl: q.rho_lo * c,
        yl: q.rho_lo * s,
        xh: q.rho_hi * c,
        yh: q.rho_hi * s,
    }
}

/// Intersects the vertical line x = `x` with the quadrilateral between
/// samples with vertices `v0`, `v1` and feeds the amplitude interval to
/// `acc`. The quadrilateral is convex (two of its sides lie on rays from the
/// origin less than π apart, and each of the other two vertices lies on the
/// inner side of the opposite ray's line), so the line meets it in one
/// closed interval: from the lowest to the highest point where it meets an
/// edge (edges counted closed; a vertical edge on the line contributes both
/// ends).
#[inline]
fn quad(v0: &Verts, v1: &Verts, x: f64, p: &SectorParams, acc: &mut Acc) {
    let pts = [
        (v0.xl, v0.yl),
        (v1.xl, v1.yl),
        (v1.xh, v1.yh),
        (v0.xh, v0.yh),
    ];
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |y: f64| {
        if y < lo {
            lo = y;
        }
        if y > hi {
            hi = y;
        }
    };
    for e in 0..4 {
        // Each edge from its end with the smaller x: an edge shared by two
        // neighbouring cells (the ray of one angle sample) then gives both
        // the same y bit for bit, and a point on it cannot fall into a
        // round-off gap between them.
        let (s, t) = (pts[e], pts[(e + 1) & 3]);
        let ((xa, ya), (xb, yb)) = if s.0 <= t.0 { (s, t) } else { (t, s) };
        if xa == xb {
            if xa == x {
                take(ya);
                take(yb);
            }
        } else if (xa <= x && x <= xb) || (xb <= x && x <= xa) {
            take(ya + (x - xa) * (yb - ya) / (xb - xa));
        }
    }
    if lo <= hi {
        acc.add(p.r0 + lo / p.a_scale, p.r0 + hi / p.a_scale);
    }
}

fn scan_sector<S: SectorSource>(s: &S, omega1: f64, acc: &mut Acc) {
    let p = s.params();
    let x = omega1 - p.omega0;
    let ax = libm::fabs(x);
    let n = s.len();
    let Some(mut a) = s.sample(0) else { return };
    let mut va: Option<Verts> = None;
    for j in 1..n {
        let Some(b) = s.sample(j) else { return };
        // The quad lies in the disc of radius max ρ_hi of its two samples
        // (computed vertices never leave it: |ρ·cos| ≤ ρ in IEEE rounding):
        // skip it without trigonometry when the line misses that disc.
        let reach = if a.rho_hi > b.rho_hi {
            a.rho_hi
        } else {
            b.rho_hi
        };
        if ax <= reach {
            let v0 = match va {
                Some(v) => v,
                None => verts(&a),
            };
            let v1 = verts(&b);
            quad(&v0, &v1, x, &p, acc);
            if acc.inside {
                return;
            }
            va = Some(v1);
        } else {
            va = None;
        }
        a = b;
    }
}

/// The verdict for a measured amplitude `amplitude` \[m\] at LP speed
/// `omega1` \[rad/s\] (see the [module docs](super): vertical cross-section of
/// the band at `omega1`, margins in metres of amplitude). Cost: one pass
/// over the samples, trigonometry only for quadrilaterals within reach of
/// the speed; no allocation, constant stack.
pub fn check<B: BandSource + ?Sized>(band: &B, omega1: f64, amplitude: f64) -> Verdict {
    if !(omega1.is_finite() && amplitude.is_finite()) {
        return Verdict::InvalidInput;
    }
    let mut acc = Acc {
        r: amplitude,
        inside: false,
        hit: false,
        down: f64::INFINITY,
        up: f64::INFINITY,
    };
    for k in 0..band.sector_count() {
        if let Some(s) = band.sector(k) {
            scan_sector(&s, omega1, &mut acc);
            if acc.inside {
                break;
            }
        }
    }
    acc.verdict()
}

/// Smallest and largest ω1 \[rad/s\] of any band vertex: the speed range in
/// which [`check`] can answer other than `OutOfRange` (`None` for an empty
/// band).
pub fn omega_range<B: BandSource + ?Sized>(band: &B) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for k in 0..band.sector_count() {
        let Some(s) = band.sector(k) else { continue };
        let p = s.params();
        for j in 0..s.len() {
            let Some(q) = s.sample(j) else { break };
            let v = verts(&q);
            for x in [v.xl, v.xh] {
                let w = p.omega0 + x;
                if w < lo {
                    lo = w;
                }
                if w > hi {
                    hi = w;
                }
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}
