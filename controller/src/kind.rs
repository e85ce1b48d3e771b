//! Which control law a lane runs, as carried in [`cosim_bus::ParamsHeader::controller`].

/// The control laws the controller process builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum ControllerKind {
    /// PID per joint (Eq. 13); parameters per lane: `[kp, ki, kd]` for each joint.
    Pid = 1,
    /// Fuzzy PID per joint (§2.3.2); parameters per lane: see the fuzzy layout.
    FuzzyPid = 2,
}

impl ControllerKind {
    /// Decodes a wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Pid),
            2 => Some(Self::FuzzyPid),
            _ => None,
        }
    }
}
