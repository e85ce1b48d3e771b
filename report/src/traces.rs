//! The traces of one replayed episode (per control step: reference, angle, velocity,
//! error, torque of every joint; the tool position by forward kinematics) and their CSV
//! file, `traces_A.csv` etc.
//!
//! Floats are written with Rust's `{}` for `f64`, the shortest text that reads back to the
//! same bits, so a trace read from its file is bit-identical to the one written, and the
//! objectives recomputed from it equal the controller's exactly.

use anyhow::{bail, Context};
use cosim_controller::objectives::{Accumulator, Objective, ObjectiveValues};
use std::path::Path;

/// One episode's traces: step k = 0..steps-1 holds `y_k` (the state the controller
/// observed at `t_k = k dt`) and `u_k` (the torque it held over `[t_k, t_k+1)`), the
/// very samples the objectives sum (`cosim_controller::objectives`). Per-joint vectors
/// are step-major (`k * dof + j`).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Number of joints.
    pub dof: usize,
    /// `t_k = k dt` (s).
    pub t: Vec<f64>,
    /// Reference angle (rad).
    pub q_ref: Vec<f64>,
    /// Angle (rad).
    pub q: Vec<f64>,
    /// Angular velocity (rad/s).
    pub qd: Vec<f64>,
    /// Error `q_ref - q` (rad), as the controller computes it.
    pub e: Vec<f64>,
    /// Torque (N·m), as the controller sent it (clamped to the joint's limit).
    pub tau: Vec<f64>,
    /// Tool position of the reference angles by forward kinematics (mm, base frame).
    pub ee_ref: Vec<[f64; 3]>,
    /// Tool position of the angles by forward kinematics (mm, base frame).
    pub ee: Vec<[f64; 3]>,
    /// Cartesian deviation `|ee - ee_ref|` (mm).
    pub dev: Vec<f64>,
}

/// The per-joint quantities of a trace's file, in column order (joint j's columns are
/// `q_ref_j, q_j, qd_j, e_j, tau_j`, joints numbered from 1).
pub const JOINT_COLUMNS: [&str; 5] = ["q_ref", "q", "qd", "e", "tau"];

/// The tool columns, after the joints'.
pub const TOOL_COLUMNS: [&str; 7] = [
    "ee_ref_x", "ee_ref_y", "ee_ref_z", "ee_x", "ee_y", "ee_z", "ee_dev",
];

impl Trace {
    /// An empty trace of `dof` joints.
    pub fn new(dof: usize) -> Self {
        Trace {
            dof,
            t: Vec::new(),
            q_ref: Vec::new(),
            q: Vec::new(),
            qd: Vec::new(),
            e: Vec::new(),
            tau: Vec::new(),
            ee_ref: Vec::new(),
            ee: Vec::new(),
            dev: Vec::new(),
        }
    }

    /// Number of control steps.
    pub fn steps(&self) -> usize {
        self.t.len()
    }

    /// Joint `j`'s (from 0) values of a step-major vector `v` of this trace, against t.
    pub fn joint_series(&self, v: &[f64], j: usize) -> Vec<(f64, f64)> {
        self.t
            .iter()
            .enumerate()
            .map(|(k, &t)| (t, v[k * self.dof + j]))
            .collect()
    }

    /// The measures a trace recomputes exactly: the sums over its steps (the others need
    /// the final state and the torque limits, which a trace file does not hold; the replay
    /// checks every measure against the study's, bit for bit).
    pub const RECOMPUTED: [Objective; 4] = [
        Objective::Itae,
        Objective::Effort,
        Objective::ErrorNorm,
        Objective::TorqueNorm,
    ];

    /// The measures of [`Self::RECOMPUTED`] recomputed from the trace with the
    /// controller's own accumulation (`cosim_controller::objectives::Accumulator`), in its
    /// order: steps, then joints (the other measures are meaningless here).
    pub fn objectives(&self, dt: f64) -> ObjectiveValues {
        let mut acc = Accumulator::default();
        for (k, &t) in self.t.iter().enumerate() {
            for j in 0..self.dof {
                let i = k * self.dof + j;
                acc.add(t, dt, self.e[i], self.tau[i]);
            }
        }
        acc.values()
    }

    /// The file's header: `t`, then per joint `q_ref_1, q_1, qd_1, e_1, tau_1`, ..., then
    /// [`TOOL_COLUMNS`].
    pub fn header(dof: usize) -> Vec<String> {
        let mut h = vec!["t".to_string()];
        for j in 1..=dof {
            h.extend(JOINT_COLUMNS.iter().map(|c| format!("{c}_{j}")));
        }
        h.extend(TOOL_COLUMNS.iter().map(|c| c.to_string()));
        h
    }

    /// Writes the trace as CSV at `path`.
    pub fn write_csv(&self, path: &Path) -> anyhow::Result<()> {
        let mut w = csv::Writer::from_path(path)
            .with_context(|| format!("could not write {}", path.display()))?;
        w.write_record(Self::header(self.dof))?;
        let mut row: Vec<String> = Vec::new();
        for k in 0..self.steps() {
            row.clear();
            row.push(self.t[k].to_string());
            for j in 0..self.dof {
                let i = k * self.dof + j;
                for v in [self.q_ref[i], self.q[i], self.qd[i], self.e[i], self.tau[i]] {
                    row.push(v.to_string());
                }
            }
            let tool = self.ee_ref[k].iter().chain(&self.ee[k]);
            row.extend(
                tool.chain(std::iter::once(&self.dev[k]))
                    .map(f64::to_string),
            );
            w.write_record(&row)?;
        }
        w.flush()
            .with_context(|| format!("could not write {}", path.display()))?;
        Ok(())
    }

    /// Reads a trace of `dof` joints written by [`Trace::write_csv`].
    pub fn read_csv(path: &Path, dof: usize) -> anyhow::Result<Self> {
        let name = path.display();
        let mut r =
            csv::Reader::from_path(path).with_context(|| format!("could not read {name}"))?;
        let header: Vec<String> = r
            .headers()
            .with_context(|| format!("{name}: no header"))?
            .iter()
            .map(str::to_string)
            .collect();
        let want = Self::header(dof);
        if header != want {
            bail!(
                "{name}: the columns are not those of a {dof}-joint trace (expected {}); was it written by this run?",
                want.join(",")
            );
        }
        let mut trace = Trace::new(dof);
        for (n, record) in r.records().enumerate() {
            let line = n + 2;
            let record = record.with_context(|| format!("{name}: line {line} is not CSV"))?;
            let mut values = Vec::with_capacity(want.len());
            for (c, field) in record.iter().enumerate() {
                let v: f64 = field.parse().with_context(|| {
                    format!(
                        "{name}: line {line}, column `{}`: `{field}` is not a number",
                        want[c]
                    )
                })?;
                values.push(v);
            }
            if values.len() != want.len() {
                bail!(
                    "{name}: line {line} has {} fields, the header {}",
                    values.len(),
                    want.len()
                );
            }
            trace.t.push(values[0]);
            for j in 0..dof {
                let b = 1 + j * JOINT_COLUMNS.len();
                trace.q_ref.push(values[b]);
                trace.q.push(values[b + 1]);
                trace.qd.push(values[b + 2]);
                trace.e.push(values[b + 3]);
                trace.tau.push(values[b + 4]);
            }
            let b = 1 + dof * JOINT_COLUMNS.len();
            trace.ee_ref.push([values[b], values[b + 1], values[b + 2]]);
            trace.ee.push([values[b + 3], values[b + 4], values[b + 5]]);
            trace.dev.push(values[b + 6]);
        }
        if trace.steps() == 0 {
            bail!("{name}: holds no step");
        }
        Ok(trace)
    }
}
