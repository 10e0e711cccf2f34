//! Worker processes pinned to CPUs (`cambrain worker --cpus`).
//!
//! Two worker processes of one thread each on a 2-core machine scale better
//! when each keeps a core of its own, zenoh's threads with it: `cambrain
//! bench --only two-workers` gave 2 workers over 1 at 1.95 against 1.91 at
//! the median of eight alternating pairs with `taskset`, higher in seven;
//! with the pairs of `--cpus` and of whole bench runs, 19 of 25
//! (EXPERIMENTS.md section 4, 2026-12-24).
//! Pinning the evaluation threads alone gave nothing: the gain is in
//! keeping each process's wake-ups on its own core. Pinning is for machines
//! the workers have to themselves: a pinned thread cannot move away from a
//! core that other work has taken, so it is never the default.

use std::io;

/// Parses a CPU list as `taskset -c` and `/proc` write them: `0-3`,
/// `0,2,5-7`. Each CPU once, in the order given.
pub fn parse_cpus(s: &str) -> Result<Vec<usize>, String> {
    let mut out: Vec<usize> = Vec::new();
    // Where in the list: the part, and the list when it has more than one.
    let at = |part: &str| match part == s {
        true => format!("{s:?}"),
        false => format!("{part:?} in the CPU list {s:?}"),
    };
    let number = |t: &str| {
        t.trim()
            .parse::<usize>()
            .map_err(|_| format!("{} is not a CPU number", at(t)))
    };
    for part in s.split(',') {
        let (first, last) = match part.split_once('-') {
            Some((a, b)) => (number(a)?, number(b)?),
            None => {
                let n = number(part)?;
                (n, n)
            }
        };
        if last < first {
            return Err(format!("{} runs backwards: write {last}-{first}", at(part)));
        }
        if last - first >= 4096 {
            return Err(format!("{} names over 4096 CPUs", at(part)));
        }
        for cpu in first..=last {
            if out.contains(&cpu) {
                return Err(format!("CPU {cpu} is twice in the CPU list {s:?}"));
            }
            out.push(cpu);
        }
    }
    Ok(out)
}

/// A CPU list as a command-line value (see [`parse_cpus`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CpuList(pub Vec<usize>);

impl std::str::FromStr for CpuList {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        parse_cpus(s).map(CpuList)
    }
}

/// The CPUs this process may run on, in increasing order.
pub fn allowed() -> io::Result<Vec<usize>> {
    imp::allowed()
}

/// Keeps the calling thread on `cpu` from now on.
pub fn pin_current_thread(cpu: usize) -> io::Result<()> {
    imp::pin(&[cpu])
}

/// Keeps the calling thread on the CPUs of `cpus` from now on, and every
/// thread it starts after this: called before the async runtime starts, it
/// keeps zenoh's threads there too.
pub fn pin_current_thread_to(cpus: &[usize]) -> io::Result<()> {
    imp::pin(cpus)
}

/// Checks that every CPU of `cpus` is one this process may run on; the
/// error names the first that is not, and those that are.
pub fn check(cpus: &[usize]) -> Result<(), String> {
    let ok = allowed().map_err(|e| format!("--cpus: this system cannot pin threads ({e})"))?;
    match cpus.iter().find(|c| !ok.contains(c)) {
        None => Ok(()),
        Some(c) => Err(format!(
            "--cpus: CPU {c} is not one this process may run on (it may use {ok:?})"
        )),
    }
}

#[cfg(target_os = "linux")]
mod imp {
    use std::io;

    use nix::sched::{sched_getaffinity, sched_setaffinity, CpuSet};
    use nix::unistd::Pid;

    pub fn allowed() -> io::Result<Vec<usize>> {
        let set = sched_getaffinity(Pid::from_raw(0)).map_err(io::Error::from)?;
        Ok((0..CpuSet::count())
            .filter(|&c| set.is_set(c).unwrap_or(false))
            .collect())
    }

    pub fn pin(cpus: &[usize]) -> io::Result<()> {
        let mut set = CpuSet::new();
        for &cpu in cpus {
            set.set(cpu).map_err(io::Error::from)?;
        }
        // Pid 0: the calling thread, not the whole process.
        sched_setaffinity(Pid::from_raw(0), &set).map_err(io::Error::from)
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    use std::io;

    fn unsupported() -> io::Error {
        io::Error::new(
            io::ErrorKind::Unsupported,
            "pinning threads to CPUs is built for Linux only",
        )
    }

    pub fn allowed() -> io::Result<Vec<usize>> {
        Err(unsupported())
    }

    pub fn pin(_cpus: &[usize]) -> io::Result<()> {
        Err(unsupported())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_lists_parse_as_taskset_writes_them() {
        assert_eq!(parse_cpus("3"), Ok(vec![3]));
        assert_eq!(parse_cpus("0-3"), Ok(vec![0, 1, 2, 3]));
        assert_eq!(parse_cpus("0,2,5-6"), Ok(vec![0, 2, 5, 6]));
        assert_eq!(parse_cpus("4,1"), Ok(vec![4, 1]));
        for bad in ["", "a", "1,", "3-1", "0-2,1", "-1", "0-99999"] {
            let e = parse_cpus(bad).expect_err(bad);
            assert!(
                e.contains(&format!("{bad:?}")) || e.contains("CPU 1 is twice"),
                "{bad}: {e}"
            );
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_pinned_thread_runs_on_its_cpu_alone_and_others_keep_theirs() {
        let before = allowed().unwrap();
        let cpu = *before.last().unwrap();
        let inside = std::thread::spawn(move || {
            pin_current_thread(cpu).unwrap();
            allowed().unwrap()
        })
        .join()
        .unwrap();
        assert_eq!(inside, vec![cpu]);
        // Only that thread: this one may still run anywhere it could.
        assert_eq!(allowed().unwrap(), before);
        assert!(check(&[cpu]).is_ok());
        let e = check(&[100_000]).unwrap_err();
        assert!(e.contains("CPU 100000"), "{e}");
    }
}
