//! CPU time: of this process, of its finished children and of the calling thread [s].

/// User + system CPU seconds of this process so far, all its threads (getrusage).
pub fn process_seconds() -> f64 {
    rusage_seconds(libc::RUSAGE_SELF)
}

/// User + system CPU seconds of the finished, waited-for child processes so far.
pub fn children_seconds() -> f64 {
    rusage_seconds(libc::RUSAGE_CHILDREN)
}

fn rusage_seconds(who: libc::c_int) -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes into the struct we own; `who` is one of the libc constants.
    unsafe { libc::getrusage(who, &mut u) };
    let s = |t: libc::timeval| t.tv_sec as f64 + 1e-6 * t.tv_usec as f64;
    s(u.ru_utime) + s(u.ru_stime)
}

/// CPU seconds of the calling thread so far (CLOCK_THREAD_CPUTIME_ID).
pub fn thread_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the struct it is given; the clock id is a constant.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Work on this thread shows on the thread's and the process's clocks, by about as much.
    #[test]
    fn busy_work_is_counted() {
        let (p0, t0) = (process_seconds(), thread_seconds());
        let mut x = 0.0f64;
        for i in 0..20_000_000u64 {
            x += (i as f64).sqrt();
        }
        std::hint::black_box(x);
        let (dp, dt) = (process_seconds() - p0, thread_seconds() - t0);
        assert!(dt > 0.0 && dp > 0.0, "thread {dt} s, process {dp} s");
        assert!(dp >= 0.9 * dt - 0.02, "process {dp} s < thread {dt} s");
    }
}
