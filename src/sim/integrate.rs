//! Time integration: fixed-step RK4 and adaptive Dormand–Prince 5(4) on the Lie group.
//!
//! Both are explicit Runge–Kutta methods in the chart `q = q₀ ⊕ δ` of the step's start
//! ([`super::lie`]): stage `i` evaluates `q₀ ⊕ h Σⱼ aᵢⱼ δ̇ⱼ`, `v₀ + h Σⱼ aᵢⱼ v̇ⱼ`, and
//! the step ends at `q₀ ⊕ h Σ bⱼ δ̇ⱼ`, `v₀ + h Σ bⱼ v̇ⱼ`. Dormand–Prince uses the
//! difference of its 5th- and embedded 4th-order solutions as the error estimate,
//! `err = ‖eᵢ/scᵢ‖_rms` with `sc = atol + rtol·|x|` (`x` = the chart increment for
//! positions, the larger of `|v₀|`, `|v₁|` for velocities), accepts when `err ≤ 1` and
//! sets `h ← h·min(5, max(0.2, 0.9 err^{−1/5}))`; its last stage is the next step's
//! first (FSAL). A stage that blows up in an adaptive step (penetration beyond the
//! limit, non-finite acceleration) is treated as a rejected step; only when the step
//! cannot shrink further is the error returned. Steps are shortened to land exactly
//! on the output times, so outputs are never interpolated.
//!
//! Events — a contact made or lost, a joint stop engaged or released — are detected
//! between accepted steps by a change of sign of the gap (penetration `d`; distance
//! beyond the stop range) and timed by linear interpolation of the gap within the step.

use nalgebra::{DVector, Vector3};

use super::forces::ContactForce;
use super::lie::chart_rate;
use super::{SimData, SimError, SimModel};
use crate::model::Model;

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classical 4th-order Runge–Kutta with step `dt` (s).
    Rk4 { dt: f64 },
    /// Dormand–Prince 5(4) with error control: relative and absolute tolerances, largest
    /// step `h_max` (s).
    DormandPrince { rtol: f64, atol: f64, h_max: f64 },
}

/// What to simulate and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// End time (s); the run starts at 0.
    pub t_end: f64,
    /// Output rate (Hz): states are recorded at `k / output_rate`.
    pub output_rate: f64,
    pub integrator: Integrator,
}

/// Kind of a detected event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    ContactMade,
    ContactLost,
    StopEngaged,
    StopReleased,
}

/// An event: what, on which contact or element, when.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time (s), linearly interpolated within the step.
    pub time: f64,
    pub kind: EventKind,
    /// Contact or joint-element name.
    pub name: String,
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    pub steps: usize,
    pub rejected: usize,
    pub evaluations: usize,
    /// Smallest and largest accepted step (s).
    pub h_min: f64,
    pub h_max: f64,
}

/// The recorded motion at the output times.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub t: Vec<f64>,
    pub q: Vec<DVector<f64>>,
    pub v: Vec<DVector<f64>>,
    /// Accelerations `v̇` (tangent space).
    pub a: Vec<DVector<f64>>,
    /// Contact forces per sample, one per contact (base frame).
    pub contact: Vec<Vec<ContactForce>>,
    /// Contact-point positions per sample, base frame (m).
    pub contact_point: Vec<Vec<Vector3<f64>>>,
    /// Base acceleration per sample, base frame (m/s²).
    pub base_accel: Vec<Vector3<f64>>,
    /// Generalised forces of the joint elements and actuators per sample (nv; N, N·m).
    pub tau_joint: Vec<DVector<f64>>,
    /// The actuators' share of `tau_joint` per sample (nv; N·m).
    pub tau_act: Vec<DVector<f64>>,
    /// Controller state per sample (the lagged torques of eq. 15, N·m; empty without).
    pub ctrl: Vec<Vec<f64>>,
    /// Bushing wrenches per sample, one per bushing (base frame; empty without).
    pub bushing: Vec<Vec<super::bushing::BushingForce>>,
    pub events: Vec<Event>,
    pub stats: Stats,
}

struct Tableau {
    c: &'static [f64],
    a: &'static [&'static [f64]],
    b: &'static [f64],
    /// `b − b̂` (error weights); empty for fixed-step methods.
    e: &'static [f64],
    /// Last stage evaluated at the step's end (`a[last] = b`).
    fsal: bool,
}

const RK4: Tableau = Tableau {
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    e: &[],
    fsal: false,
};

const DOPRI5: Tableau = Tableau {
    c: &[0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0],
    a: &[
        &[],
        &[0.2],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
        ],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
        &[
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ],
    b: &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
        0.0,
    ],
    e: &[
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
    fsal: true,
};

/// Buffers of the stepper, allocated once per run.
struct Stepper {
    kd: Vec<DVector<f64>>,
    kv: Vec<DVector<f64>>,
    delta: DVector<f64>,
    vs: DVector<f64>,
    qs: DVector<f64>,
    q1: DVector<f64>,
    v1: DVector<f64>,
    d1: DVector<f64>,
    a_cur: DVector<f64>,
    kz: Vec<Vec<f64>>,
    z: Vec<f64>,
    z1: Vec<f64>,
    zdot_cur: Vec<f64>,
    evaluations: usize,
}

impl Stepper {
    fn new(nq: usize, nv: usize, nz: usize) -> Self {
        Stepper {
            kd: vec![DVector::zeros(nv); 7],
            kv: vec![DVector::zeros(nv); 7],
            delta: DVector::zeros(nv),
            vs: DVector::zeros(nv),
            qs: DVector::zeros(nq),
            q1: DVector::zeros(nq),
            v1: DVector::zeros(nv),
            d1: DVector::zeros(nv),
            a_cur: DVector::zeros(nv),
            kz: vec![vec![0.0; nz]; 7],
            z: vec![0.0; nz],
            z1: vec![0.0; nz],
            zdot_cur: vec![0.0; nz],
            evaluations: 0,
        }
    }

    /// One Runge–Kutta step of size `h` from `(t, q, v)` (acceleration there in
    /// `a_cur`). Leaves the end state in `q1`, `v1` and returns the error norm (0 for
    /// methods without an error estimate). After a fixed-step method `sd` is *not* at
    /// the end state; after an FSAL method it is.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        tab: &Tableau,
        sim: &SimModel,
        sd: &mut SimData,
        t: f64,
        h: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        tol: (f64, f64),
    ) -> Result<f64, SimError> {
        let model = sim.model();
        let s = tab.c.len();
        let nz = self.z.len();
        self.kd[0].copy_from(v);
        self.kv[0].copy_from(&self.a_cur);
        self.kz[0].copy_from_slice(&self.zdot_cur);
        for i in 1..s {
            self.delta.fill(0.0);
            self.vs.copy_from(v);
            sd.ctrl_state.copy_from_slice(&self.z);
            for (j, &aij) in tab.a[i].iter().enumerate() {
                if aij != 0.0 {
                    self.delta.axpy(h * aij, &self.kd[j], 1.0);
                    self.vs.axpy(h * aij, &self.kv[j], 1.0);
                    for r in 0..nz {
                        sd.ctrl_state[r] += h * aij * self.kz[j][r];
                    }
                }
            }
            model.integrate_into(q, &self.delta, 1.0, &mut self.qs);
            sim.eval(sd, t + tab.c[i] * h, &self.qs, &self.vs, None)?;
            self.evaluations += 1;
            self.kv[i].copy_from(&sd.data.ddq);
            self.kz[i].copy_from_slice(&sd.ctrl_rate);
            let (d, vs, kd) = (&self.delta, &self.vs, &mut self.kd[i]);
            chart_rate(model, d.as_slice(), vs.as_slice(), kd.as_mut_slice());
        }
        self.d1.fill(0.0);
        self.v1.copy_from(v);
        self.z1.copy_from_slice(&self.z);
        for (j, &bj) in tab.b.iter().enumerate() {
            if bj != 0.0 {
                self.d1.axpy(h * bj, &self.kd[j], 1.0);
                self.v1.axpy(h * bj, &self.kv[j], 1.0);
                for r in 0..nz {
                    self.z1[r] += h * bj * self.kz[j][r];
                }
            }
        }
        model.integrate_into(q, &self.d1, 1.0, &mut self.q1);
        if tab.e.is_empty() {
            return Ok(0.0);
        }
        let (rtol, atol) = tol;
        let nv = v.len();
        let mut sum = 0.0;
        for i in 0..nv {
            let (mut ed, mut ev) = (0.0, 0.0);
            for (j, &ej) in tab.e.iter().enumerate() {
                ed += ej * self.kd[j][i];
                ev += ej * self.kv[j][i];
            }
            let sc_d = atol + rtol * self.d1[i].abs();
            let sc_v = atol + rtol * v[i].abs().max(self.v1[i].abs());
            sum += (h * ed / sc_d).powi(2) + (h * ev / sc_v).powi(2);
        }
        for r in 0..nz {
            let ez: f64 = tab
                .e
                .iter()
                .enumerate()
                .map(|(j, &ej)| ej * self.kz[j][r])
                .sum();
            let sc = atol + rtol * self.z[r].abs().max(self.z1[r].abs());
            sum += (h * ez / sc).powi(2);
        }
        Ok((sum / (2 * nv + nz).max(1) as f64).sqrt())
    }
}

/// Gap functions of the events: contact penetrations, then stop excursions.
fn gaps(sim: &SimModel, sd: &SimData, out: &mut Vec<f64>) {
    out.clear();
    out.extend(sd.contact.iter().map(|c| c.penetration));
    for (e, &(th, _)) in sim.elements().iter().zip(&sd.coord) {
        if let super::JointLaw::Stop { min, max, .. } = e.law {
            out.push((min - th).max(th - max));
        }
    }
}

fn record(
    tr: &mut Trajectory,
    sim: &SimModel,
    sd: &SimData,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
) {
    tr.t.push(t);
    tr.q.push(q.clone());
    tr.v.push(v.clone());
    tr.a.push(sd.data.ddq.clone());
    tr.contact.push(sd.contact.clone());
    tr.contact_point.push(sd.contact_point.clone());
    tr.base_accel.push(sim.base().accel(t));
    tr.tau_joint.push(sd.tau.clone());
    tr.tau_act.push(sd.tau_act.clone());
    tr.ctrl.push(sd.ctrl_state.clone());
    tr.bushing.push(sd.bushing.clone());
}

fn bad(message: &str) -> SimError {
    SimError::BadParameter {
        what: "simulation options".into(),
        message: message.into(),
    }
}

/// Simulate from `(q0, v0)` at `t = 0` to `opts.t_end`, calling `progress(t)` after each
/// recorded sample. Returns the motion at the output times, or the first error.
pub fn simulate(
    sim: &SimModel,
    sd: &mut SimData,
    q0: &DVector<f64>,
    v0: &DVector<f64>,
    opts: &SimOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<Trajectory, SimError> {
    let model = sim.model();
    if q0.len() != model.nq() || v0.len() != model.nv() {
        return Err(bad(&format!(
            "initial state has {} positions and {} velocities; model '{}' needs {} and {}",
            q0.len(),
            v0.len(),
            model.name(),
            model.nq(),
            model.nv()
        )));
    }
    if !(opts.t_end > 0.0 && opts.t_end.is_finite()) {
        return Err(bad("t_end must be > 0"));
    }
    if !(opts.output_rate > 0.0 && opts.output_rate.is_finite()) {
        return Err(bad("output_rate must be > 0"));
    }
    let (tab, mut h, tol, adaptive) = match opts.integrator {
        Integrator::Rk4 { dt } => {
            if !(dt > 0.0 && dt.is_finite()) {
                return Err(bad("rk4 dt must be > 0"));
            }
            (&RK4, dt, (0.0, 0.0), false)
        }
        Integrator::DormandPrince { rtol, atol, h_max } => {
            if !(rtol > 0.0 && atol > 0.0 && h_max > 0.0 && rtol.is_finite() && atol.is_finite()) {
                return Err(bad("dormand_prince needs rtol, atol, h_max > 0"));
            }
            (&DOPRI5, h_max.min(1e-3), (rtol, atol), true)
        }
    };
    let h_cap = match opts.integrator {
        Integrator::Rk4 { dt } => dt,
        Integrator::DormandPrince { h_max, .. } => h_max,
    };
    let n_out = (opts.t_end * opts.output_rate + 1e-9).floor() as usize;
    let mut tr = Trajectory {
        t: Vec::with_capacity(n_out + 1),
        q: Vec::with_capacity(n_out + 1),
        v: Vec::with_capacity(n_out + 1),
        a: Vec::with_capacity(n_out + 1),
        contact: Vec::with_capacity(n_out + 1),
        contact_point: Vec::with_capacity(n_out + 1),
        base_accel: Vec::with_capacity(n_out + 1),
        tau_joint: Vec::with_capacity(n_out + 1),
        tau_act: Vec::with_capacity(n_out + 1),
        ctrl: Vec::with_capacity(n_out + 1),
        bushing: Vec::with_capacity(n_out + 1),
        events: Vec::new(),
        stats: Stats {
            h_min: f64::INFINITY,
            ..Stats::default()
        },
    };
    let mut st = Stepper::new(model.nq(), model.nv(), sim.n_ctrl_state());
    let mut q = q0.clone();
    let mut v = v0.clone();
    let mut t = 0.0;
    sim.initial_ctrl_state(sd, &q, &v);
    st.z.copy_from_slice(&sd.ctrl_state);
    sim.eval(sd, t, &q, &v, None)?;
    st.evaluations += 1;
    st.a_cur.copy_from(&sd.data.ddq);
    st.zdot_cur.copy_from_slice(&sd.ctrl_rate);
    record(&mut tr, sim, sd, t, &q, &v);
    progress(t);
    let (mut g_prev, mut g_new) = (Vec::new(), Vec::new());
    gaps(sim, sd, &mut g_prev);
    let names: Vec<(&str, bool)> = sim
        .contacts()
        .iter()
        .map(|c| (c.name.as_str(), true))
        .chain(
            sim.elements()
                .iter()
                .filter(|e| matches!(e.law, super::JointLaw::Stop { .. }))
                .map(|e| (e.name.as_str(), false)),
        )
        .collect();
    let mut k_out = 1;
    while k_out <= n_out {
        let t_next = k_out as f64 / opts.output_rate;
        let h_try = h.min(h_cap).min(t_next - t);
        let result = st.step(tab, sim, sd, t, h_try, &q, &v, tol);
        let err = match result {
            Ok(e) => e,
            Err(e) if adaptive && h_try > 1e-10 => {
                tr.stats.rejected += 1;
                h = h_try * 0.25;
                let _ = e;
                continue;
            }
            Err(e) => return Err(e),
        };
        if adaptive && !(err <= 1.0) {
            tr.stats.rejected += 1;
            let fac = if err.is_finite() {
                (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
            } else {
                0.2
            };
            h = h_try * fac;
            if h < 1e-12 * t.abs().max(1.0) {
                return Err(SimError::StepUnderflow { time: t, step: h });
            }
            continue;
        }
        // Accepted.
        let landed = h_try == t_next - t;
        t = if landed { t_next } else { t + h_try };
        std::mem::swap(&mut q, &mut st.q1);
        std::mem::swap(&mut v, &mut st.v1);
        std::mem::swap(&mut st.z, &mut st.z1);
        model.normalize(&mut q);
        if !tab.fsal {
            sd.ctrl_state.copy_from_slice(&st.z);
            sim.eval(sd, t, &q, &v, None)?;
            st.evaluations += 1;
        } else if let Some(body) = non_finite_body(model, &q, &v) {
            return Err(SimError::BlowUp {
                time: t,
                body: model.bodies()[body].name.clone(),
                reason: "state is not finite".into(),
            });
        }
        st.a_cur.copy_from(&sd.data.ddq);
        st.zdot_cur.copy_from_slice(&sd.ctrl_rate);
        tr.stats.steps += 1;
        tr.stats.h_min = tr.stats.h_min.min(h_try);
        tr.stats.h_max = tr.stats.h_max.max(h_try);
        gaps(sim, sd, &mut g_new);
        for (i, (&g0, &g1)) in g_prev.iter().zip(&g_new).enumerate() {
            if (g0 > 0.0) != (g1 > 0.0) {
                let frac = if g0.is_finite() && g1.is_finite() && g0 != g1 {
                    g0 / (g0 - g1)
                } else {
                    1.0
                };
                let (name, is_contact) = names[i];
                let kind = match (is_contact, g1 > 0.0) {
                    (true, true) => EventKind::ContactMade,
                    (true, false) => EventKind::ContactLost,
                    (false, true) => EventKind::StopEngaged,
                    (false, false) => EventKind::StopReleased,
                };
                tr.events.push(Event {
                    time: t - h_try + frac.clamp(0.0, 1.0) * h_try,
                    kind,
                    name: name.to_string(),
                });
            }
        }
        std::mem::swap(&mut g_prev, &mut g_new);
        if adaptive {
            let fac = if err > 0.0 {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            } else {
                5.0
            };
            // A step shortened to land on an output time says nothing about the next.
            let clipped = h_try < h.min(h_cap);
            h = if clipped { h } else { h_try * fac };
        }
        if landed {
            record(&mut tr, sim, sd, t, &q, &v);
            progress(t);
            k_out += 1;
        }
    }
    tr.stats.evaluations = st.evaluations;
    Ok(tr)
}

/// The body of the first non-finite coordinate of `q` (nq, indexed through the
/// joints' `idx_q`) or velocity of `v` (nv, through `body_of_dof`).
fn non_finite_body(model: &Model, q: &DVector<f64>, v: &DVector<f64>) -> Option<usize> {
    if let Some(k) = q.iter().position(|x| !x.is_finite()) {
        return model
            .bodies()
            .iter()
            .position(|b| (b.joint.idx_q..b.joint.idx_q + b.joint.nq()).contains(&k));
    }
    v.iter()
        .position(|x| !x.is_finite())
        .map(|k| model.body_of_dof(k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::builtin::huston17;

    /// nq ≠ nv on huston17 (quaternions): a bad coordinate or velocity names the body
    /// that owns it, not the DOF at the same index.
    #[test]
    fn a_non_finite_state_names_the_body_that_owns_it() {
        let m = huston17().unwrap();
        assert_ne!(m.nq(), m.nv());
        let (q0, v0) = (m.neutral(), DVector::zeros(m.nv()));
        assert_eq!(non_finite_body(&m, &q0, &v0), None);
        let last = m.bodies().len() - 1;
        let mut q = q0.clone();
        q[m.bodies()[last].joint.idx_q] = f64::NAN;
        assert_eq!(non_finite_body(&m, &q, &v0), Some(last));
        let mut v = v0.clone();
        v[m.nv() - 1] = f64::INFINITY;
        assert_eq!(
            non_finite_body(&m, &q0, &v),
            Some(m.body_of_dof(m.nv() - 1))
        );
        assert_eq!(m.body_of_dof(m.nv() - 1), last);
    }
}
