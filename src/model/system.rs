//! The linear state-space form every vehicle model realises.

/// Linear state-space form of a vehicle with its actuators closed in:
/// `x' = A x + B u`, `u` the road velocities at the model's wheels (m/s,
/// one per road input). Outputs are *signals*, rows over the extended
/// vector `ξ = [x; u]` (a nonzero `u` part is direct feedthrough), and
/// harvested powers are quadratic forms `p = ξᵀ Q ξ`. Matrices are
/// row-major so that models refill a system in place without allocating.
///
/// Conventions the kernels rely on: signal 0 is the acceleration the
/// ISO 2631 weighting applies to (body or seat point), and power form 0 is
/// the total over every actuator.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VehicleSystem {
    /// System matrix A, n×n row-major.
    pub a: Vec<f64>,
    /// Road-velocity input matrix B, n×m row-major.
    pub b: Vec<f64>,
    /// Number of road inputs m.
    pub inputs: usize,
    /// Number of states n (kept beside the matrices so that the hot loops
    /// do not divide to find it).
    states: usize,
    /// Output signals, each a row of n + m entries over `ξ`.
    pub signals: Vec<f64>,
    /// Power quadratic forms over `ξ`, each (n+m)² row-major; form 0 is
    /// the total, then one per actuator when the model has several.
    pub powers: Vec<f64>,
    /// Model constants the output rules use (e.g. the tire load per unit
    /// deflection), indexed by the model's rules.
    pub scales: Vec<f64>,
    /// One entry per actuator: its force and relative-velocity signals and
    /// its travel-life rating.
    pub actuators: Vec<ActuatorSignals>,
    /// Whether the power forms are the actuators' own
    /// ([`VehicleSystem::use_actuator_forms`]), built only when read.
    actuator_forms: bool,
    /// Those forms, built on first read.
    built_forms: std::cell::OnceCell<Vec<f64>>,
}

/// Where an actuator's force and stroke velocity are among the signals,
/// and what its roller screw is rated for (paper Eq. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorSignals {
    /// Signal index of the actuator force F, N.
    pub force: usize,
    /// Signal index of the stroke (relative) velocity ż, m/s.
    pub stroke_velocity: usize,
    /// Dynamic load rating C, N.
    pub dynamic_load_rating: f64,
    /// Screw lead S, m.
    pub lead: f64,
    /// Static preload F_0, N.
    pub preload: f64,
    /// Coil loss per squared force `r_c / k_a²`, W/N²: the actuator's
    /// harvested power is `p = −F ż − (r_c / k_a²) F²`.
    pub coil_loss: f64,
}

impl VehicleSystem {
    /// Number of states n.
    pub fn order(&self) -> usize {
        self.states
    }

    /// Length of the extended vector `ξ = [x; u]`.
    pub fn extended(&self) -> usize {
        self.order() + self.inputs
    }

    /// Entry (i, j) of A.
    pub fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.order() + j]
    }

    /// Entry (i, k) of B.
    pub fn b(&self, i: usize, k: usize) -> f64 {
        self.b[i * self.inputs + k]
    }

    /// Number of signals.
    pub fn signal_count(&self) -> usize {
        self.signals.len() / self.extended()
    }

    /// Number of power forms.
    #[inline]
    pub fn power_count(&self) -> usize {
        if self.actuator_forms {
            return self.actuators.len() + 1;
        }
        let e = self.extended();
        self.powers.len() / (e * e)
    }

    /// Signal `s` as a row over `ξ`.
    pub fn signal(&self, s: usize) -> &[f64] {
        let e = self.extended();
        &self.signals[s * e..(s + 1) * e]
    }

    /// Signal `s` restricted to the states (its part over `x`).
    pub fn state_signal(&self, s: usize) -> &[f64] {
        &self.signal(s)[..self.order()]
    }

    /// Power form `k` over `ξ`, (n+m)² row-major.
    #[inline]
    pub fn power(&self, k: usize) -> &[f64] {
        let e = self.extended();
        &self.forms()[k * e * e..(k + 1) * e * e]
    }

    /// Every power form, built first if they are the actuators'.
    #[inline]
    fn forms(&self) -> &[f64] {
        if self.actuator_forms {
            self.built_forms
                .get_or_init(|| self.actuator_form_matrices())
        } else {
            &self.powers
        }
    }

    /// Declares the power forms to be the actuators' own: form 0 their
    /// total, then form `1 + c` actuator c's
    /// `p_c = −F_c ż_c − (r_c / k_a²) F_c²` (the arithmetic of
    /// [`crate::actuator::Actuator::power_form`]) over its force and
    /// stroke-velocity signals. They are built only if read: a kernel that
    /// computes the power moments from the actuators' signal covariances
    /// never needs them.
    pub fn use_actuator_forms(&mut self) {
        self.powers.clear();
        self.actuator_forms = true;
    }

    /// Whether the power forms are the actuators' own.
    pub fn has_actuator_forms(&self) -> bool {
        self.actuator_forms
    }

    /// The actuators' forms (see [`VehicleSystem::use_actuator_forms`]).
    fn actuator_form_matrices(&self) -> Vec<f64> {
        let e = self.extended();
        let size = e * e;
        let mut forms = vec![0.0; (self.actuators.len() + 1) * size];
        let (total, each) = forms.split_at_mut(size);
        for (a, q) in self.actuators.iter().zip(each.chunks_exact_mut(size)) {
            let (f, g) = (self.signal(a.force), self.signal(a.stroke_velocity));
            for i in 0..e {
                for j in 0..e {
                    q[i * e + j] = -0.5 * (f[i] * g[j] + g[i] * f[j]) - a.coil_loss * f[i] * f[j];
                }
            }
        }
        for (i, t) in total.iter_mut().enumerate() {
            *t = each.chunks_exact(size).map(|q| q[i]).sum();
        }
        forms
    }

    /// Whether any signal or power form reads the road input directly: such
    /// a system has infinite variances on a white-velocity road.
    pub fn has_feedthrough(&self) -> bool {
        let (n, e) = (self.order(), self.extended());
        let signal_d = self
            .signals
            .chunks(e)
            .any(|r| r[n..].iter().any(|v| *v != 0.0));
        let power_d = self
            .forms()
            .chunks(e * e)
            .any(|q| (0..e).any(|i| (0..e).any(|j| (i >= n || j >= n) && q[i * e + j] != 0.0)));
        signal_d || power_d
    }

    /// A as a faer matrix (for the general solvers).
    pub fn a_mat(&self) -> faer::Mat<f64> {
        faer::Mat::from_fn(self.order(), self.order(), |i, j| self.a(i, j))
    }

    /// Empties the buffers (keeping their capacity) for a model to refill:
    /// A and B zeroed to n×n and n×m, no signals, forms or actuators.
    pub fn clear(&mut self, states: usize, inputs: usize) {
        self.a.clear();
        self.a.resize(states * states, 0.0);
        self.b.clear();
        self.b.resize(states * inputs, 0.0);
        self.start(states, inputs);
    }

    /// Sets A and B from rows (allocation-free once warm), with no signals,
    /// forms or actuators yet.
    #[inline]
    pub fn set_dynamics(&mut self, a: &[f64], b: &[f64], inputs: usize) {
        self.a.clear();
        self.a.extend_from_slice(a);
        self.b.clear();
        self.b.extend_from_slice(b);
        self.start(b.len() / inputs, inputs);
    }

    #[inline]
    fn start(&mut self, states: usize, inputs: usize) {
        self.states = states;
        self.inputs = inputs;
        self.signals.clear();
        self.powers.clear();
        self.scales.clear();
        self.actuators.clear();
        if self.actuator_forms {
            self.actuator_forms = false;
            self.built_forms.take();
        }
    }

    /// Appends a signal row over `ξ` (zero-padded to n + m).
    pub fn push_signal(&mut self, row: &[f64]) {
        let e = self.extended();
        debug_assert!(row.len() <= e);
        self.signals.extend_from_slice(row);
        if row.len() < e {
            self.signals.extend(std::iter::repeat_n(0.0, e - row.len()));
        }
    }

    /// Appends the power form `q` ((n+m)² entries, row-major).
    pub fn push_power_form(&mut self, q: &[f64]) {
        debug_assert_eq!(q.len(), self.extended() * self.extended());
        self.powers.extend_from_slice(q);
    }

    /// Appends a power form and returns it for filling: every entry must
    /// be written (its previous contents are unspecified).
    pub fn push_power(&mut self) -> &mut [f64] {
        let e = self.extended();
        let start = self.powers.len();
        self.powers.resize(start + e * e, 0.0);
        &mut self.powers[start..]
    }
}
