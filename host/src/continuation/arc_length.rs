//! One leg of the pseudo-arc-length continuation: tangent predictor,
//! bordered corrector, step control, and the events (folds, band edges)
//! between consecutive accepted points.

use super::engine::Corrected;
use super::folds::{locate_fold, segment_samples};
use super::grazing::locate_edge;
use super::{dot, fail, Sweep, Termination, NB, NQ};

/// The outcome of one predictor–corrector attempt.
enum Attempt {
    /// Accepted: the corrected point, its exact tangent (oriented along
    /// the path), the arc step taken and whether it lands on the end speed.
    Accepted {
        c: Corrected,
        t_new: Vec<f64>,
        h: f64,
        reach_end: bool,
    },
    /// Rejected: retry with the (already halved) step.
    Retry,
}

impl Sweep<'_, '_> {
    /// Continues from (u0, ω1 = w0) in contact until the path leaves contact
    /// moving forward (returns that speed) or the sweep ends.
    pub(super) fn arc_length_leg(&mut self, u0: &[f64], w0: f64) -> Result<f64, Termination> {
        let mut y = self.eng.scale(u0, w0);
        let mut e_omega = vec![0.0; NB];
        e_omega[NQ] = 1.0;
        let mut tau = self.eng.tangent(&y, &e_omega).map_err(|e| fail(w0, e))?;
        if tau[NQ] < 0.0 {
            tau.iter_mut().for_each(|v| *v = -*v);
        }
        let settings = self.settings;
        loop {
            let Attempt::Accepted {
                c,
                t_new,
                h,
                reach_end,
            } = self.attempt(&y, &tau, &e_omega)?
            else {
                continue;
            };
            // The tangent sign follows the path (last row of the bordered
            // system is τ, so τᵀ t_new > 0 orients it).
            self.arc += h;
            self.stats.newton_iterations += c.iterations as u64;
            let arc = self.arc;
            let grid = settings.amplitude_grid;
            let p = self
                .eng
                .point(&c.y, &t_new, arc, c.iterations, grid)
                .map_err(|e| fail(c.y[NQ] * settings.omega_scale, e))?;
            self.segment_events((&y, &tau), (&c.y, &t_new), h, p.in_contact, p.r_h);
            let leaves = !p.in_contact && p.contact_points == 0 && t_new[NQ] > 0.0;
            let w_new = p.omega1;
            self.push(p);
            self.stats.continuation_points += 1;
            if self.points.len() >= settings.max_points {
                return Err(Termination::MaxPoints);
            }
            if reach_end || w_new >= settings.to {
                return Err(Termination::EndReached);
            }
            y = c.y;
            tau = t_new;
            // Easy corrections (one factorisation, few chord steps) grow the
            // step; hard ones shrink it.
            self.ds = if c.factorisations == 1 && c.iterations <= 5 {
                (self.ds * 1.5).min(settings.max_step)
            } else if c.factorisations >= 3 || c.iterations >= 9 {
                (self.ds * 0.6).max(settings.min_step)
            } else {
                self.ds
            };
            if leaves {
                return Ok(w_new);
            }
        }
    }

    /// One predictor–corrector step of arc length `ds` from `y` (tangent
    /// `tau`), clipped so that a forward path lands on `to`; rejects (and
    /// halves `ds`) a failed corrector or a large turn of the tangent.
    fn attempt(&mut self, y: &[f64], tau: &[f64], e_omega: &[f64]) -> Result<Attempt, Termination> {
        let settings = self.settings;
        // Predictor, clipped so that a forward path lands on `to`.
        let mut h = self.ds;
        let w_now = y[NQ] * settings.omega_scale;
        let reach_end = tau[NQ] > 0.0 && w_now + h * tau[NQ] * settings.omega_scale >= settings.to;
        if reach_end {
            h = ((settings.to - w_now) / (tau[NQ] * settings.omega_scale)).max(0.0);
        }
        let yp: Vec<f64> = y.iter().zip(tau).map(|(a, t)| a + h * t).collect();
        let corrected = if reach_end {
            // Fix ω = to exactly: the constraint row is e_ω.
            let mut yp2 = yp.clone();
            yp2[NQ] = settings.to / settings.omega_scale;
            self.eng.correct(&yp2, e_omega, settings, false)
        } else {
            self.eng.correct(&yp, tau, settings, false)
        };
        let Some(c) = corrected else {
            self.stats.rejected_steps += 1;
            self.ds *= 0.5;
            if self.ds < settings.min_step {
                return Err(Termination::StepTooSmall {
                    omega1: w_now,
                    step: self.ds,
                });
            }
            return Ok(Attempt::Retry);
        };
        // The exact tangent at the new point (the corrector's may come from
        // chord factors), so that every sign change of dω/ds between two
        // points is seen; oriented along τ.
        let mut t_new = self
            .eng
            .tangent(&c.y, tau)
            .map_err(|e| fail(c.y[NQ] * settings.omega_scale, e))?;
        if dot(&t_new, tau) < 0.0 {
            t_new.iter_mut().for_each(|v| *v = -*v);
        }
        // Reject large turns of the tangent (would skip structure).
        let turn = dot(&t_new, tau).abs().min(1.0).acos();
        if turn > settings.max_turn && !reach_end && self.ds > settings.min_step * 4.0 {
            self.stats.rejected_steps += 1;
            self.ds *= 0.5;
            return Ok(Attempt::Retry);
        }
        Ok(Attempt::Accepted {
            c,
            t_new,
            h,
            reach_end,
        })
    }

    /// Events on the accepted segment from (y0, t0) to (y1, t1) of arc
    /// length `h`, ending at a point with contact flag `in_contact` and
    /// amplitude `r_h`: folds (sign changes of dω/ds) and, where contact
    /// changes, the grazing point as a band edge (unless the previous
    /// point already is one).
    fn segment_events(
        &mut self,
        (y0, t0): (&[f64], &[f64]),
        (y1, t1): (&[f64], &[f64]),
        h: f64,
        in_contact: bool,
        r_h: f64,
    ) {
        let settings = self.settings;
        let grid = settings.amplitude_grid;
        let arc0 = self.arc - h;
        // Fold between the previous point and this one?
        let samples = segment_samples(&mut self.eng, (y0, t0), (y1, t1), h, settings);
        for w in samples.windows(2) {
            if w[0].t[NQ] * w[1].t[NQ] < 0.0 {
                if let Some(f) =
                    locate_fold(&mut self.eng, (y0, t0), &w[0], &w[1], arc0, settings, grid)
                {
                    self.observer.on_fold(&f);
                    self.folds.push(f);
                }
            }
        }
        let prev = self.points.last().map(|q| q.in_contact);
        let prev_is_edge = self.edges.last() == Some(&(self.points.len().wrapping_sub(1)));
        if prev.is_some_and(|q| q != in_contact) && !prev_is_edge {
            let r0 = self.points.last().map_or(f64::NAN, |q| q.r_h);
            if let Some(q) = locate_edge(&mut self.eng, y0, t0, [r0, r_h], h, arc0, settings, grid)
            {
                self.push(q);
                self.edges.push(self.points.len() - 1);
                self.stats.continuation_points += 1;
            }
        }
    }
}
