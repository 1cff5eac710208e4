//! Stage 4, path tracking: each interpolated state's deviation from the handle's path, every
//! state measured or, for labels, only as far as needed.

use super::*;

/// What the tracking stage measured over the interpolated states.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// The part's opening at each state checked (the nearest point of the handle's path; from
    /// `tracking_as_needed`, where that point was not searched for, the opening of the part
    /// sample it rounds to).
    pub openings: Vec<f64>,
    pub max_translation: f64,
    pub max_rotation: f64,
    /// The first state off the path, if any.
    pub deviation: Option<(usize, Failure)>,
}

impl Checker<'_> {
    pub(super) fn track(&self, tip: &Pose) -> crate::object::articulation::PathDistance {
        self.art.tracking(tip, self.opts.path_translation, self.opts.path_rotation)
    }

    /// Stage 4, path tracking: the deviation of every interpolated state from the handle's
    /// path. Stops at the first deviation unless the recorder keeps every state.
    pub fn tracking<R: Recorder>(&self, height: usize, base: &Pose, states: &[Vec<f64>], rec: &mut R) -> Tracking {
        let kin = &self.robots[height].robot.kin;
        let mut tr = Tracking {
            openings: Vec::with_capacity(states.len()),
            max_translation: 0.0,
            max_rotation: 0.0,
            deviation: None,
        };
        for (k, q) in states.iter().enumerate() {
            let d = self.track(&(base * kin.fk_tip(q)));
            tr.max_translation = tr.max_translation.max(d.translation);
            tr.max_rotation = tr.max_rotation.max(d.rotation);
            tr.openings.push(d.s);
            if tr.deviation.is_none()
                && (d.translation >= self.opts.path_translation || d.rotation >= self.opts.path_rotation)
            {
                tr.deviation = Some((
                    k,
                    Failure::Deviation { step: k, translation: d.translation, rotation: d.rotation, whole: None },
                ));
                if !R::ALL {
                    return tr;
                }
            }
            rec.state(|| StepState {
                q: q.clone(),
                opening: d.s,
                translation: d.translation,
                rotation: d.rotation,
                collisions: Vec::new(),
            });
        }
        tr
    }

    /// What `tracking` measures for a decode that keeps nothing (`FirstFailure`), the same
    /// fields to the bit, with tracking's search run only for the states whose answer needs it.
    /// Each state's translation-nearest path point (`path_distance`) bounds the search's
    /// answer: its max(translation / tol_t, rotation / tol_r) is at most the nearest point's
    /// f, so a state with f < 1 is on the path (a distance at or above a tolerance has a ratio
    /// at or above 1: division rounds monotonically), its distances are at most f times the
    /// tolerances (the maxima only need the states whose bound reaches the largest distance
    /// measured), and its opening lies within `Articulation::tracking_window` of the nearest
    /// point's (the collision check only needs the part sample it rounds to; where the whole
    /// window rounds to one, that sample's own opening stands for it). With
    /// `stop_at_deviation` it ends at the first state off the path, as `tracking` does;
    /// `openings` then stop there too.
    pub fn tracking_as_needed(
        &self,
        height: usize,
        base: &Pose,
        states: &[Vec<f64>],
        stop_at_deviation: bool,
    ) -> Tracking {
        let kin = &self.robots[height].robot.kin;
        let (tol_t, tol_r) = (self.opts.path_translation, self.opts.path_rotation);
        let art = &self.art;
        let n = states.len();
        let (mut tips, mut near, mut exact) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        // Each state's max(translation / tol_t, rotation / tol_r) at its nearest point.
        let mut f_near = Vec::with_capacity(n);
        let mut deviation = None;
        for (k, q) in states.iter().enumerate() {
            let tip = base * kin.fk_tip(q);
            let nd = art.path_distance(&tip);
            let f = nd.ratio(tol_t, tol_r);
            // f ≥ 1 (or NaN): the search decides whether the state is off the path.
            let d = (f >= 1.0 || f.is_nan()).then(|| art.tracking_from(nd, &tip, tol_t, tol_r));
            if let Some(d) = d
                && deviation.is_none()
                && (d.translation >= tol_t || d.rotation >= tol_r)
            {
                deviation = Some((
                    k,
                    Failure::Deviation { step: k, translation: d.translation, rotation: d.rotation, whole: None },
                ));
            }
            tips.push(tip);
            near.push(nd);
            f_near.push(f);
            exact.push(d);
            if deviation.is_some() && stop_at_deviation {
                break;
            }
        }
        let measure = |k: usize, exact: &mut [Option<PathDistance>]| {
            *exact[k].get_or_insert_with(|| art.tracking_from(near[k], &tips[k], tol_t, tol_r))
        };
        // The maxima: states by their bound, largest first, measured until the bound of the
        // rest falls below both maxima found (both bounds are f times a tolerance, so one
        // order serves both). A state measured already counts with its own distances.
        let mut order: Vec<usize> = (0..tips.len()).collect();
        order.sort_by(|&a, &b| f_near[b].total_cmp(&f_near[a]));
        let (mut max_translation, mut max_rotation) = (0.0f64, 0.0f64);
        for d in exact.iter().flatten() {
            max_translation = max_translation.max(d.translation);
            max_rotation = max_rotation.max(d.rotation);
        }
        for &k in &order {
            let bound = f_near[k] * (1.0 + 1e-9);
            if bound * tol_t < max_translation && bound * tol_r < max_rotation {
                break;
            }
            let d = measure(k, &mut exact);
            max_translation = max_translation.max(d.translation);
            max_rotation = max_rotation.max(d.rotation);
        }
        let openings = (0..tips.len())
            .map(|k| {
                if let Some(d) = exact[k] {
                    return d.s;
                }
                if let Some(w) = art.tracking_window(&near[k], tol_t, tol_r) {
                    let (lo, hi) = (part_sample(near[k].s - w), part_sample(near[k].s + w));
                    if lo == hi {
                        return lo as f64 / PART_SAMPLES as f64;
                    }
                }
                measure(k, &mut exact).s
            })
            .collect();
        Tracking { openings, max_translation, max_rotation, deviation }
    }
}
