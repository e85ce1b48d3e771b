"""A cosim plant in Python: the single-joint arm, integrated with numpy, served over
iceoryx2's own Python package.

It speaks the contract of docs/plant-contract.md, "Writing your own plant", and nothing else: started
by `cosim run --plant-cmd "python plant.py"`, it reads COSIM_RUN, COSIM_WORKER,
COSIM_STEP_TIMEOUT_MS and COSIM_SUBSTEPS, serves that one worker until the coordinator
sends a shutdown (or SIGTERM/SIGINT arrives, or the coordinator goes away), and exits 0.

Physics: the built-in single-joint arm (a titanium rod, radius 20 mm, length 300 mm,
4500 kg/m^3, lying along x from a revolute joint about the base's z axis) with damping
0.05 N m s/rad, armature 0.01 kg m^2, torque clamp 20 N m and range +-pi, under each
episode's gravity (EpisodeSpec.gravity, the base frame's x, y, z in m/s^2). Each control
period is split into COSIM_SUBSTEPS steps of the same semi-implicit Euler that the
built-in rapier plant takes (damping implicit, gravity at the step's start), all lanes at
once with numpy.
"""

import ctypes
import math
import os
import signal
import sys
import time

import numpy as np
import iceoryx2 as iox

# --- the wire types (bus/src/wire.rs), field for field; no _pack_ ------------------------

MAX_LANES = 256
MAX_DOF = 16
MAX_LANE_DOF = MAX_LANES * MAX_DOF
NAME_LEN = 64
PROTOCOL_VERSION = 2

ROLE_PLANT = 1
COMMAND_RUN, COMMAND_SHUTDOWN = 1, 2
STATUS_OK, STATUS_DOF_MISMATCH, STATUS_BAD_LANES, STATUS_BAD_TORQUE = 0, 1, 2, 3
STATUS_BAD_SPEC, STATUS_GRAVITY_UNSUPPORTED = 5, 6


class Hello(ctypes.Structure):
    _fields_ = [
        ("protocol", ctypes.c_uint32),
        ("role", ctypes.c_uint32),
        ("worker", ctypes.c_uint32),
        ("dof", ctypes.c_uint32),
        ("pid", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("name", ctypes.c_uint8 * NAME_LEN),
    ]

    @staticmethod
    def type_name() -> str:
        return "cosim.v2.Hello"


class EpisodeSpec(ctypes.Structure):
    _fields_ = [
        ("episode", ctypes.c_uint64),
        ("reference", ctypes.c_uint64),
        ("dt", ctypes.c_double),
        ("gravity", ctypes.c_double * 3),
        ("command", ctypes.c_uint32),
        ("lanes", ctypes.c_uint32),
        ("dof", ctypes.c_uint32),
        ("steps", ctypes.c_uint32),
        ("torque_limit", ctypes.c_double * MAX_DOF),
        ("q0", ctypes.c_double * MAX_LANE_DOF),
        ("qd0", ctypes.c_double * MAX_LANE_DOF),
    ]

    @staticmethod
    def type_name() -> str:
        return "cosim.v2.EpisodeSpec"


class StateBatch(ctypes.Structure):
    _fields_ = [
        ("episode", ctypes.c_uint64),
        ("step", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("lanes", ctypes.c_uint32),
        ("dof", ctypes.c_uint32),
        ("status", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("q", ctypes.c_double * MAX_LANE_DOF),
        ("qd", ctypes.c_double * MAX_LANE_DOF),
    ]

    @staticmethod
    def type_name() -> str:
        return "cosim.v2.StateBatch"


class TorqueBatch(ctypes.Structure):
    _fields_ = [
        ("episode", ctypes.c_uint64),
        ("step", ctypes.c_uint64),
        ("lanes", ctypes.c_uint32),
        ("dof", ctypes.c_uint32),
        ("tau", ctypes.c_double * MAX_LANE_DOF),
    ]

    @staticmethod
    def type_name() -> str:
        return "cosim.v2.TorqueBatch"


# --- the physics -------------------------------------------------------------------------


class SingleJointArm:
    """Lanes of the single-joint arm; state in numpy arrays of shape (lanes,)."""

    DOF = 1
    NAME = "python-single-joint"
    RADIUS, LENGTH, DENSITY = 0.02, 0.3, 4500.0
    DAMPING = 0.05  # N m s/rad
    ARMATURE = 0.01  # kg m^2
    TORQUE_LIMIT = 20.0  # N m
    RANGE = (-math.pi, math.pi)

    def __init__(self, substeps: int):
        r, l = self.RADIUS, self.LENGTH
        mass = self.DENSITY * math.pi * r * r * l
        # A rod along x from the joint: transverse inertia about its centre, moved to the
        # joint axis (parallel axes), plus the drive's armature.
        self.inertia = mass * (3 * r * r + l * l) / 12 + mass * (l / 2) ** 2 + self.ARMATURE
        # Gravity pulls on the centre of mass, l/2 along the rod: m g times that lever.
        self.mass_lever = mass * l / 2
        self.gravity = (0.0, 0.0, 0.0)
        self.substeps = max(1, substeps)
        self.q = np.zeros(0)
        self.qd = np.zeros(0)

    def set_gravity(self, gravity) -> None:
        """The episode's gravity (base frame, m/s^2). Every gravity is one this arm can
        take: the component along the joint axis (z) only loads the bearing."""
        self.gravity = tuple(float(g) for g in gravity)

    def gravity_torque(self, q: np.ndarray) -> np.ndarray:
        # The centre of mass sits at (cos q, sin q, 0) l/2 in the base frame; the torque
        # about z of m g there is m l/2 (cos q g_y - sin q g_x).
        gx, gy, _ = self.gravity
        if gx == 0.0 and gy == 0.0:
            return np.zeros_like(q)
        return self.mass_lever * (np.cos(q) * gy - np.sin(q) * gx)

    def reset(self, q0: np.ndarray, qd0: np.ndarray) -> None:
        self.q = q0.astype(np.float64).copy()
        self.qd = qd0.astype(np.float64).copy()

    def advance(self, tau: np.ndarray, dt: float) -> None:
        # A lane given a non-finite torque reads NaN until its next reset, as in the built-in
        # plant; the controller then counts it as diverged.
        bad = ~np.isfinite(tau)
        tau = np.clip(np.where(bad, 0.0, tau), -self.TORQUE_LIMIT, self.TORQUE_LIMIT)
        h = dt / self.substeps
        inertia, damping = self.inertia, self.DAMPING
        lo, hi = self.RANGE
        for _ in range(self.substeps):
            # (I + h b) qd' = I qd + h (tau + tau_g(q)); q' = q + h qd'  (implicit damping,
            # gravity at the step's start)
            self.qd = (inertia * self.qd + h * (tau + self.gravity_torque(self.q))) / (
                inertia + h * damping
            )
            self.q = self.q + h * self.qd
            # The joint range is a hard, inelastic stop.
            over, under = self.q > hi, self.q < lo
            self.q = np.clip(self.q, lo, hi)
            self.qd = np.where((over & (self.qd > 0)) | (under & (self.qd < 0)), 0.0, self.qd)
        self.q[bad] = np.nan
        self.qd[bad] = np.nan


# --- serving -----------------------------------------------------------------------------

STOP = False


def request_stop(signum, frame):  # noqa: ARG001 (a signal handler's signature)
    global STOP
    STOP = True


def coordinator_gone(coordinator_pid: int, parent_pid: int) -> bool:
    if os.getppid() != parent_pid:
        return True
    if coordinator_pid <= 0:
        return False
    try:
        os.kill(coordinator_pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


class Ports:
    """The plant's node and ports of one worker, opened as the coordinator created them."""

    def __init__(self, run: str, worker: int):
        config = iox.config.default()
        config.global_cfg.prefix = iox.FileName.new(f"cosim_{run}_")
        # The node name is part of the contract: the coordinator's liveness check looks
        # for `cosim-plant-w<worker>`.
        self.node = (
            iox.NodeBuilder.new()
            .name(iox.NodeName.new(f"cosim-plant-w{worker}"))
            .config(config)
            # Python's own handlers (below) take SIGTERM/SIGINT.
            .signal_handling_mode(iox.SignalHandlingMode.Disabled)
            .create(iox.ServiceType.Ipc)
        )
        self.prefix = f"cosim/{run}/w{worker}/"
        self.episodes = self.pubsub("episode", EpisodeSpec).subscriber_builder().create()
        self.torques = self.pubsub("torque", TorqueBatch).subscriber_builder().create()
        self.states = self.pubsub("state", StateBatch).publisher_builder().create()
        self.hello = self.pubsub("hello", Hello).publisher_builder().create()
        self.wake_me = self.event("wake-plant").listener_builder().create()
        self.wake_controller = self.event("wake-controller").notifier_builder().create()
        self.wake_coordinator = self.event("wake-coordinator").notifier_builder().create()

    def pubsub(self, channel: str, payload):
        name = iox.ServiceName.new(self.prefix + channel)
        return (
            self.node.service_builder(name)
            .publish_subscribe(payload)
            .max_publishers(2)
            .max_subscribers(4)
            .max_nodes(8)
            .history_size(0)
            .subscriber_max_buffer_size(4)
            .subscriber_max_borrowed_samples(2)
            .open_or_create()
        )

    def event(self, channel: str):
        name = iox.ServiceName.new(self.prefix + channel)
        return (
            self.node.service_builder(name)
            .event()
            .max_notifiers(8)
            .max_listeners(2)
            .max_nodes(8)
            .open_or_create()
        )

    def close(self) -> None:
        """Drops every port and then the node, so no dead node is left behind."""
        for port in (
            self.episodes,
            self.torques,
            self.states,
            self.hello,
            self.wake_me,
            self.wake_controller,
            self.wake_coordinator,
        ):
            port.delete()
        # A node has no delete(): dropping the last reference removes it.
        del self.node


def send(publisher, payload_type, fill) -> None:
    """Loans a sample, lets `fill` write it in place, sends it."""
    uninit = publisher.loan_uninit()
    fill(ctypes.cast(uninit.payload_ptr, ctypes.POINTER(payload_type)).contents)
    uninit.assume_init().send()


class Plant:
    def __init__(self, ports: Ports, arm: SingleJointArm, worker: int, step_timeout: float):
        self.ports = ports
        self.arm = arm
        self.worker = worker
        self.step_timeout = step_timeout
        self.coordinator_pid = int(os.environ.get("COSIM_COORDINATOR_PID", "0") or 0)
        self.parent_pid = os.getppid()

    def wait_for(self, subscriber, deadline: float):
        """A sample from `subscriber`, or None at `deadline` or once asked to stop: poll
        for 1 ms, yielding the core (plant and controller of a worker share one core: a
        poll that does not yield keeps the controller from running), then block on the
        wake-up event in 50 ms slices."""
        spin_until = time.monotonic() + 0.001
        while True:
            sample = subscriber.receive()
            if sample is not None:
                return sample
            now = time.monotonic()
            if now >= deadline or STOP:
                return None
            if now < spin_until:
                os.sched_yield()
                continue
            try:
                self.ports.wake_me.timed_wait(
                    iox.Duration.from_secs_f64(min(0.05, max(deadline - now, 0.0)))
                )
            except iox.ListenerWaitError:
                # A signal interrupted the wait (SIGTERM sets STOP, checked above).
                pass
            if coordinator_gone(self.coordinator_pid, self.parent_pid):
                request_stop(None, None)

    def publish_state(self, spec, step: int, status: int, write: bool) -> None:
        lanes, dof = spec.lanes, self.arm.DOF

        def fill(s):
            s.episode = spec.episode
            s.step = step
            s.t = step * spec.dt
            s.lanes = lanes
            s.dof = dof
            s.status = status
            s.reserved = 0
            if write:
                n = lanes * dof
                np.ctypeslib.as_array(s.q)[:n] = self.arm.q
                np.ctypeslib.as_array(s.qd)[:n] = self.arm.qd

        send(self.ports.states, StateBatch, fill)
        self.ports.wake_controller.notify()

    def serve(self) -> None:
        dof = self.arm.DOF

        def hello(h):
            h.protocol = PROTOCOL_VERSION
            h.role = ROLE_PLANT
            h.worker = self.worker
            h.dof = dof
            h.pid = os.getpid()
            h.reserved = 0
            name = self.arm.NAME.encode()[:NAME_LEN]
            ctypes.memset(ctypes.addressof(h.name), 0, NAME_LEN)
            ctypes.memmove(ctypes.addressof(h.name), name, len(name))

        send(self.ports.hello, Hello, hello)
        self.ports.wake_coordinator.notify()

        while not STOP:
            sample = self.wait_for(self.ports.episodes, time.monotonic() + 3600)
            if sample is None:
                continue
            # Copy what is needed out of the sample and release it at once.
            s = sample.payload().contents
            spec = EpisodeSpec()
            for field in ("episode", "reference", "dt", "command", "lanes", "dof", "steps"):
                setattr(spec, field, getattr(s, field))
            gravity = tuple(s.gravity)
            lanes = spec.lanes
            ok = spec.command == COMMAND_RUN and spec.dof == dof and 1 <= lanes <= MAX_LANES
            if ok:
                n = lanes * dof
                self.arm.reset(np.ctypeslib.as_array(s.q0)[:n], np.ctypeslib.as_array(s.qd0)[:n])
            sample.delete()
            if spec.command == COMMAND_SHUTDOWN:
                return
            if spec.dof != dof:
                self.publish_state(spec, 0, STATUS_DOF_MISMATCH, False)
                continue
            if not ok:
                self.publish_state(spec, 0, STATUS_BAD_LANES, False)
                continue
            if not all(math.isfinite(g) for g in gravity):
                self.publish_state(spec, 0, STATUS_BAD_SPEC, False)
                continue
            # A plant that modelled no gravity would refuse a non-zero one here with
            # STATUS_GRAVITY_UNSUPPORTED rather than simulate without it; this arm takes any.
            self.arm.set_gravity(gravity)
            self.run_episode(spec)

    def run_episode(self, spec) -> None:
        lanes, dof = spec.lanes, self.arm.DOF
        n = lanes * dof
        self.publish_state(spec, 0, STATUS_OK, True)
        for k in range(spec.steps):
            sample = self.wait_for(self.ports.torques, time.monotonic() + self.step_timeout)
            if sample is None:
                if not STOP:
                    # No torque in time: abandon the episode (publish nothing more) and wait
                    # for the next one; the coordinator decides what happens to the run.
                    print(f"worker {self.worker}: no torque for step {k} in time; episode abandoned",
                          file=sys.stderr)
                return
            t = sample.payload().contents
            if t.episode != spec.episode or t.step != k or t.lanes != lanes or t.dof != dof:
                sample.delete()
                self.publish_state(spec, k + 1, STATUS_BAD_TORQUE, False)
                return
            tau = np.ctypeslib.as_array(t.tau)[:n].copy()
            sample.delete()
            self.arm.advance(tau, spec.dt)
            self.publish_state(spec, k + 1, STATUS_OK, True)


def main() -> int:
    iox.set_log_level_from_env_or(iox.LogLevel.Error)
    # Stop on SIGTERM/SIGINT by leaving the loop and dropping the node (not by dying).
    signal.signal(signal.SIGTERM, request_stop)
    signal.signal(signal.SIGINT, request_stop)
    try:
        run = os.environ["COSIM_RUN"]
        worker = int(os.environ["COSIM_WORKER"])
    except (KeyError, ValueError):
        print("plant.py serves one worker of a cosim run: start it with "
              "`cosim run --plant-cmd \"python plant.py\"`, which sets COSIM_RUN and COSIM_WORKER",
              file=sys.stderr)
        return 2
    step_timeout = int(os.environ.get("COSIM_STEP_TIMEOUT_MS", "5000")) / 1000.0
    substeps = int(os.environ.get("COSIM_SUBSTEPS", "1"))
    ports = Ports(run, worker)
    try:
        Plant(ports, SingleJointArm(substeps), worker, step_timeout).serve()
    finally:
        ports.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
