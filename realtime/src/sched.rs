//! Real-time service for the haptic thread: a fixed real-time priority (`SCHED_FIFO`), the
//! process's memory locked (no page fault inside the loop), the thread pinned to one CPU.
//!
//! Each is asked for, none is required: what the operating system refuses (no `CAP_SYS_NICE`,
//! say) is reported, and the loop runs anyway. The thread's policy, nice value and CPU set are
//! restored, and the memory unlocked, when the loop ends, so threads the caller spawns later do
//! not inherit a real-time policy.

use std::io;

/// What to ask the operating system for. The default asks for nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Scheduling {
    /// `SCHED_FIFO` priority, 1 (lowest) to 99, for the haptic thread; `None`: the default
    /// scheduler.
    pub fifo_priority: Option<u8>,
    /// Pin the haptic thread to this CPU (its index, as in `/proc/cpuinfo`).
    pub cpu: Option<usize>,
    /// Lock all of the process's pages, current and future, in memory.
    pub lock_memory: bool,
}

/// The answer to one request.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Grant<T> {
    /// Not asked for.
    #[default]
    NotAsked,
    /// Granted, as asked.
    Granted(T),
    /// Refused, with the operating system's error number.
    Refused {
        /// `errno`, e.g. 1 (`EPERM`) without the privilege.
        errno: i32,
    },
    /// This platform has no such service.
    Unsupported,
}

impl<T> Grant<T> {
    fn from_result(result: Result<T, i32>) -> Self {
        match result {
            Ok(value) => Self::Granted(value),
            Err(errno) => Self::Refused { errno },
        }
    }

    /// Why it was refused, in words (`None` unless refused).
    #[must_use]
    pub fn refusal(&self) -> Option<String> {
        match self {
            Self::Refused { errno } => Some(io::Error::from_raw_os_error(*errno).to_string()),
            Self::Unsupported => Some("not supported on this platform".to_owned()),
            Self::NotAsked | Self::Granted(_) => None,
        }
    }
}

/// What the haptic thread got.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct SchedulingReport {
    /// The `SCHED_FIFO` priority.
    pub fifo_priority: Grant<u8>,
    /// The CPU the thread was pinned to.
    pub cpu: Grant<usize>,
    /// Whether the process's memory was locked.
    pub memory_lock: Grant<()>,
}

impl SchedulingReport {
    /// Every refused request, as `what: why` lines.
    #[must_use]
    pub fn refusals(&self) -> Vec<String> {
        let fifo = self.fifo_priority.refusal().map(|why| format!("real-time priority (SCHED_FIFO): {why}"));
        let cpu = match self.cpu {
            // the CPU asked for is not in the thread's affinity mask (or does not exist)
            Grant::Refused { errno: 22 } => allowed_cpus().map(|allowed| {
                format!(
                    "CPU pinning: the CPU asked for is not one this process may run on (its CPUs: {allowed})"
                )
            }),
            _ => None,
        }
        .or_else(|| self.cpu.refusal().map(|why| format!("CPU pinning: {why}")));
        let lock = self.memory_lock.refusal().map(|why| format!("memory locking: {why}"));
        [fifo, cpu, lock].into_iter().flatten().collect()
    }
}

/// The CPUs this thread may run on, as ranges (`0–1`, `0, 2–3`); `None` off Linux.
fn allowed_cpus() -> Option<String> {
    #[cfg(target_os = "linux")]
    {
        let allowed = rustix::thread::sched_getaffinity(None).ok()?;
        let cpus: Vec<usize> =
            (0..rustix::thread::CpuSet::MAX_CPU).filter(|&cpu| allowed.is_set(cpu)).collect();
        let mut ranges: Vec<(usize, usize)> = Vec::new();
        for cpu in cpus {
            match ranges.last_mut() {
                Some((_, last)) if *last + 1 == cpu => *last = cpu,
                _ => ranges.push((cpu, cpu)),
            }
        }
        let shown: Vec<String> =
            ranges.iter().map(|&(a, b)| if a == b { a.to_string() } else { format!("{a}–{b}") }).collect();
        Some(shown.join(", "))
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// Whether this thread may run on `cpu`, with the CPUs it may run on when it may not
/// (`Ok` off Linux, where nothing is pinned).
///
/// # Errors
/// The CPUs it may run on, as ranges (`0–1`).
pub fn check_cpu(cpu: usize) -> Result<(), String> {
    #[cfg(target_os = "linux")]
    {
        let Ok(allowed) = rustix::thread::sched_getaffinity(None) else { return Ok(()) };
        if cpu < rustix::thread::CpuSet::MAX_CPU && allowed.is_set(cpu) {
            return Ok(());
        }
        Err(allowed_cpus().unwrap_or_default())
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = cpu;
        Ok(())
    }
}

/// The last CPU this thread may run on, when it may run on two or more: a CPU for the haptic
/// thread away from CPU 0, where interrupts usually land. `None` on one CPU, or off Linux.
#[must_use]
pub fn last_allowed_cpu() -> Option<usize> {
    #[cfg(target_os = "linux")]
    {
        let allowed = rustix::thread::sched_getaffinity(None).ok()?;
        (allowed.count() >= 2)
            .then(|| (0..rustix::thread::CpuSet::MAX_CPU).rev().find(|&cpu| allowed.is_set(cpu)))?
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// The calling thread's real-time service while this value lives: asked for on creation,
/// the thread's policy, priority and CPUs restored on drop (a loop of its own, such as a
/// device's, holds one around its steps; [`RealTimeRunner`](super::RealTimeRunner) does).
pub struct Elevated {
    report: SchedulingReport,
    #[cfg(target_os = "linux")]
    saved: linux::Saved,
}

impl Elevated {
    /// Asks for `scheduling` for the calling thread.
    #[must_use]
    pub fn new(scheduling: Scheduling) -> Self {
        #[cfg(target_os = "linux")]
        {
            let (report, saved) = linux::elevate(scheduling);
            Self { report, saved }
        }
        #[cfg(not(target_os = "linux"))]
        {
            let unsupported = |asked: bool| if asked { Grant::Unsupported } else { Grant::NotAsked };
            Self {
                report: SchedulingReport {
                    fifo_priority: unsupported(scheduling.fifo_priority.is_some()),
                    cpu: unsupported(scheduling.cpu.is_some()),
                    memory_lock: unsupported(scheduling.lock_memory),
                },
            }
        }
    }

    /// What was granted.
    #[must_use]
    pub fn report(&self) -> SchedulingReport {
        self.report
    }
}

impl core::fmt::Debug for Elevated {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Elevated").field("report", &self.report).finish_non_exhaustive()
    }
}

impl Drop for Elevated {
    fn drop(&mut self) {
        #[cfg(target_os = "linux")]
        linux::restore(&self.report, &self.saved);
    }
}

#[cfg(target_os = "linux")]
mod linux {
    use super::{Grant, Scheduling, SchedulingReport};
    use rustix::mm::{mlockall, munlockall, MlockAllFlags};
    use rustix::process::{getpriority_process, setpriority_process};
    use rustix::thread::{sched_getaffinity, sched_setaffinity, CpuSet};
    use thread_priority::{
        set_thread_priority_and_policy, thread_native_id, thread_schedule_policy_param, Error,
        RealtimeThreadSchedulePolicy, ScheduleParams, ThreadPriority, ThreadSchedulePolicy,
    };

    const EINVAL: i32 = 22;

    /// What to put back.
    pub(super) struct Saved {
        policy: Option<(ThreadSchedulePolicy, ScheduleParams)>,
        nice: Option<i32>,
        cpus: Option<CpuSet>,
    }

    fn errno(error: &Error) -> i32 {
        match error {
            Error::OS(errno) => *errno,
            _ => EINVAL,
        }
    }

    pub(super) fn elevate(asked: Scheduling) -> (SchedulingReport, Saved) {
        let thread = thread_native_id();
        let saved = Saved {
            policy: thread_schedule_policy_param(thread).ok(),
            nice: getpriority_process(None).ok(),
            cpus: sched_getaffinity(None).ok(),
        };
        let mut report = SchedulingReport::default();
        if asked.lock_memory {
            report.memory_lock = Grant::from_result(
                mlockall(MlockAllFlags::CURRENT | MlockAllFlags::FUTURE).map_err(|e| e.raw_os_error()),
            );
        }
        if let Some(cpu) = asked.cpu {
            report.cpu = Grant::from_result(if cpu < CpuSet::MAX_CPU {
                let mut set = CpuSet::new();
                set.set(cpu);
                sched_setaffinity(None, &set).map(|()| cpu).map_err(|e| e.raw_os_error())
            } else {
                Err(EINVAL)
            });
        }
        if let Some(priority) = asked.fifo_priority {
            let fifo = ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo);
            let value = ThreadPriority::from_posix(ScheduleParams { sched_priority: i32::from(priority) });
            report.fifo_priority = Grant::from_result(
                set_thread_priority_and_policy(thread, value, fifo).map(|()| priority).map_err(|e| errno(&e)),
            );
        }
        (report, saved)
    }

    /// Puts back what was changed; a failure here leaves the thread as it was elevated.
    pub(super) fn restore(report: &SchedulingReport, saved: &Saved) {
        let thread = thread_native_id();
        if let (Grant::Granted(_), Some((policy, params))) = (report.fifo_priority, saved.policy) {
            let value = match policy {
                ThreadSchedulePolicy::Realtime(_) => ThreadPriority::from_posix(params),
                // the policy goes back first; the nice value that comes with it is replaced below
                ThreadSchedulePolicy::Normal(_) => ThreadPriority::Max,
            };
            let _ = set_thread_priority_and_policy(thread, value, policy);
            if let Some(nice) = saved.nice {
                let _ = setpriority_process(None, nice);
            }
        }
        if let (Grant::Granted(_), Some(cpus)) = (report.cpu, &saved.cpus) {
            let _ = sched_setaffinity(None, cpus);
        }
        if let Grant::Granted(()) = report.memory_lock {
            let _ = munlockall();
        }
    }
}
