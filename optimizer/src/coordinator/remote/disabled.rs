//! [`HostPool`] in a build without the `hosts` feature: a type with no values, so that
//! the ensemble's code for hosts compiles unchanged and can never run.

use super::HostsView;
use std::time::Duration;

/// No hosts can be attached in this build (see [`super::HOSTS_FEATURE_MISSING`]).
pub(crate) enum HostPool {}

impl HostPool {
    /// Never called: there is no pool.
    pub fn serving(&self) -> usize {
        match *self {}
    }

    /// Never called: there is no pool.
    pub fn view(&self) -> HostsView {
        match *self {}
    }

    /// Never called: there is no pool.
    pub fn timeout(&self) -> Duration {
        match *self {}
    }

    /// Never called: there is no pool.
    pub(crate) fn describe_hosts(&self) -> String {
        match *self {}
    }

    /// Never called: there is no pool.
    pub fn close(&mut self) {
        match *self {}
    }
}
