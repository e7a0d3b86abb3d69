//! The team thread's scheduling slice. On Linux's EEVDF scheduler (kernel 6.12 and later) a
//! thread may ask for a shorter slice than the default; its deadlines come sooner, so a
//! simulator woken by a robot's Actions no longer preempts the team in the middle of the next
//! `sendto`. That preemption was most of the first answer's reaction tail each cycle
//! (docs/performance.md). Older kernels ignore the request for ordinary threads; other systems
//! have nothing to ask.

use std::time::Duration;

use clap::Args;

/// The `--slice-us` option of the commands that field robots.
#[derive(Args, Debug, Clone, Copy)]
pub struct SliceArgs {
    /// Scheduling slice the team's thread asks of Linux, in µs (100–100000; 0 keeps the
    /// kernel's default): shorter keeps a woken simulator from preempting a robot's answer.
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    slice_us: u32,
}

impl SliceArgs {
    /// Asks for the slice on the calling thread (the runtime's, inherited by threads it spawns
    /// later); a refusal is logged, never fatal.
    pub fn apply(&self) {
        if self.slice_us == 0 {
            return;
        }
        let slice = Duration::from_micros(u64::from(self.slice_us.max(100)));
        match ask_slice(slice) {
            Ok(true) => tracing::debug!(?slice, "scheduling slice set"),
            Ok(false) => tracing::debug!("not an ordinary thread: the scheduling slice is left"),
            Err(e) => tracing::warn!("cannot set the scheduling slice: {e}"),
        }
    }
}

/// Sets the calling thread's slice, keeping its policy, nice value and reset-on-fork flag.
/// `Ok(false)` for a thread that is not SCHED_OTHER or SCHED_BATCH (a real-time one keeps its
/// own rules).
#[cfg(target_os = "linux")]
pub fn ask_slice(slice: Duration) -> std::io::Result<bool> {
    let mut attr = current_attr()?;
    let policy = attr.sched_policy as libc::c_int;
    if policy != libc::SCHED_OTHER && policy != libc::SCHED_BATCH {
        return Ok(false);
    }
    attr.size = attr_size();
    attr.sched_flags &= libc::SCHED_FLAG_RESET_ON_FORK as u64;
    attr.sched_runtime = u64::try_from(slice.as_nanos()).unwrap_or(u64::MAX);
    // SAFETY: `attr` is a valid, initialised sched_attr whose `size` field is its own size;
    // the kernel only reads it. Thread id 0 is the calling thread.
    let done = unsafe {
        libc::syscall(
            libc::SYS_sched_setattr,
            0,
            &attr as *const libc::sched_attr,
            0,
        )
    };
    if done != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(true)
}

/// The calling thread's slice as the kernel holds it (0 on kernels without custom slices).
#[cfg(all(test, target_os = "linux"))]
pub fn current_slice() -> std::io::Result<Duration> {
    Ok(Duration::from_nanos(current_attr()?.sched_runtime))
}

#[cfg(target_os = "linux")]
fn current_attr() -> std::io::Result<libc::sched_attr> {
    let mut attr = libc::sched_attr {
        size: 0,
        sched_policy: 0,
        sched_flags: 0,
        sched_nice: 0,
        sched_priority: 0,
        sched_runtime: 0,
        sched_deadline: 0,
        sched_period: 0,
    };
    // SAFETY: the kernel writes at most `attr_size()` bytes into `attr`, which is that large.
    let done = unsafe {
        libc::syscall(
            libc::SYS_sched_getattr,
            0,
            &mut attr as *mut libc::sched_attr,
            attr_size(),
            0,
        )
    };
    if done != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(attr)
}

#[cfg(target_os = "linux")]
fn attr_size() -> u32 {
    std::mem::size_of::<libc::sched_attr>() as u32
}

#[cfg(not(target_os = "linux"))]
pub fn ask_slice(_slice: Duration) -> std::io::Result<bool> {
    Ok(false)
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// On a kernel with custom slices the thread reads back what it asked for; an older one
    /// accepts the request and keeps its default (0). The nice value survives the request, and
    /// other threads keep their own slice.
    #[test]
    fn the_slice_is_set_on_the_calling_thread_only() {
        let asked = Duration::from_micros(300);
        let seen = std::thread::spawn(move || {
            // SAFETY: plain syscalls on the calling thread (thread id 0 / its own tid).
            let tid = unsafe { libc::syscall(libc::SYS_gettid) } as libc::id_t;
            let niced = unsafe { libc::setpriority(libc::PRIO_PROCESS, tid, 3) };
            assert_eq!(niced, 0, "{}", std::io::Error::last_os_error());
            let set = ask_slice(asked);
            (
                set,
                current_slice().ok(),
                current_attr().map(|a| a.sched_nice).ok(),
            )
        })
        .join()
        .expect("the thread ends");
        match seen {
            (Ok(true), slice, nice) => {
                assert!(
                    slice == Some(asked) || slice == Some(Duration::ZERO),
                    "{slice:?}"
                );
                assert_eq!(nice, Some(3));
            }
            // A sandbox that forbids the call: nothing to check, and apply() only warns.
            (Err(e), _, _) if matches!(e.raw_os_error(), Some(libc::EPERM | libc::ENOSYS)) => {}
            other => panic!("{other:?}"),
        }
        assert_ne!(
            current_slice().ok(),
            Some(asked),
            "the test's own thread is untouched"
        );
    }
}
