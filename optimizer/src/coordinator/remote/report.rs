//! What the remote hosts did in a run: the progress line shows it, and `result.json`
//! records it in its `run` section.

use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// One host's share of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HostRecord {
    /// Its name.
    pub name: String,
    /// Episodes it runs at once (its workers).
    pub slots: usize,
    /// Episodes (batches of particles) it ran.
    pub episodes: u64,
    /// Particles it ran.
    pub particles: u64,
    /// Episodes sent to it that went back into the queue.
    pub requeued: u64,
    /// How often its liveliness token went away.
    pub left: u64,
    /// Seconds from sending its episodes to their replies, summed.
    pub round_trip_seconds: f64,
    /// Seconds it said it spent on them, summed: the difference is the overhead of
    /// going through the network.
    pub host_seconds: f64,
}

/// Who served a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HostsReport {
    /// Episodes the local workers ran.
    pub local_episodes: u64,
    /// Particles the local workers ran.
    pub local_particles: u64,
    /// Every host seen, in the order they showed up.
    pub hosts: Vec<HostRecord>,
    /// Episodes that went back into the queue (a host left, timed out, was busy or sent
    /// a malformed reply).
    pub requeued: u64,
}

impl HostsReport {
    /// One line: `local 12 episodes, a 10, b 8 (b left 1x); 3 re-queued`.
    pub fn line(&self) -> String {
        let mut parts = vec![format!("local {} episodes", self.local_episodes)];
        for h in &self.hosts {
            let mut p = format!("{} {}", h.name, h.episodes);
            if h.left > 0 {
                p.push_str(&format!(" (left {}x)", h.left));
            }
            parts.push(p);
        }
        format!("{}; {} re-queued", parts.join(", "), self.requeued)
    }
}

/// What happened to a host, and when (kept only by a view made
/// [`HostsView::with_events`], for `cosim bench hosts --simulate`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HostEvent {
    /// The host.
    pub host: String,
    /// What happened.
    pub kind: HostEventKind,
    /// When the coordinator saw it.
    pub at: std::time::SystemTime,
}

/// What a [`HostEvent`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HostEventKind {
    /// Its liveliness token went away.
    Left,
    /// An episode sent to it went back into the queue.
    Requeued,
}

/// A live, shared [`HostsReport`].
#[derive(Clone, Debug, Default)]
pub struct HostsView {
    report: Arc<Mutex<HostsReport>>,
    /// When hosts left and episodes went back, if asked for.
    events: Option<Arc<Mutex<Vec<HostEvent>>>>,
}

impl HostsView {
    /// A view that also keeps when hosts left and episodes went back ([`Self::events`]).
    pub fn with_events() -> Self {
        Self {
            report: Arc::default(),
            events: Some(Arc::default()),
        }
    }

    /// The events so far (none unless made [`Self::with_events`]).
    pub fn events(&self) -> Vec<HostEvent> {
        self.events
            .as_ref()
            .and_then(|e| e.lock().ok().map(|e| e.clone()))
            .unwrap_or_default()
    }

    fn event(&self, host: &str, kind: HostEventKind) {
        if let Some(Ok(mut e)) = self.events.as_ref().map(|e| e.lock()) {
            e.push(HostEvent {
                host: host.to_string(),
                kind,
                at: std::time::SystemTime::now(),
            });
        }
    }

    /// A copy of the report now.
    pub fn snapshot(&self) -> HostsReport {
        self.report.lock().map(|r| r.clone()).unwrap_or_default()
    }

    fn with(&self, f: impl FnOnce(&mut HostsReport)) {
        if let Ok(mut r) = self.report.lock() {
            f(&mut r);
        }
    }

    fn host(r: &mut HostsReport, name: &str) -> usize {
        match r.hosts.iter().position(|h| h.name == name) {
            Some(i) => i,
            None => {
                r.hosts.push(HostRecord {
                    name: name.to_string(),
                    ..HostRecord::default()
                });
                r.hosts.len() - 1
            }
        }
    }

    pub(crate) fn local_done(&self, particles: u64) {
        self.with(|r| {
            r.local_episodes += 1;
            r.local_particles += particles;
        });
    }

    pub(crate) fn remote_done(&self, name: &str, particles: u64, round_trip: f64, host: f64) {
        self.with(|r| {
            let i = Self::host(r, name);
            let h = &mut r.hosts[i];
            h.episodes += 1;
            h.particles += particles;
            h.round_trip_seconds += round_trip;
            h.host_seconds += host;
        });
    }

    pub(crate) fn requeued(&self, name: &str) {
        self.event(name, HostEventKind::Requeued);
        self.with(|r| {
            let i = Self::host(r, name);
            r.hosts[i].requeued += 1;
            r.requeued += 1;
        });
    }

    #[cfg_attr(not(feature = "hosts"), allow(dead_code))]
    pub(crate) fn host_joined(&self, name: &str, slots: usize) {
        self.with(|r| {
            let i = Self::host(r, name);
            r.hosts[i].slots = slots;
        });
    }

    #[cfg_attr(not(feature = "hosts"), allow(dead_code))]
    pub(crate) fn host_left(&self, name: &str) {
        self.event(name, HostEventKind::Left);
        self.with(|r| {
            let i = Self::host(r, name);
            r.hosts[i].left += 1;
        });
    }
}
