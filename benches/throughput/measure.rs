//! Measurement and reporting of the throughput bench: the explicit best-of-`RUNS` timings
//! (wall clock and on-CPU), the printed and exported results, and the criterion groups.

use crate::RUNS;
use criterion::{BenchmarkGroup, Criterion, SamplingMode, measurement::WallTime};
use std::fs;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

pub(crate) fn loadavg() -> String {
    fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "n/a".into())
}

/// Explicit results: printed lines and `key value` pairs.
pub(crate) struct Report {
    pub(crate) lines: Vec<String>,
    pub(crate) values: Vec<(String, f64)>,
    pub(crate) explicit: bool,
}

impl Report {
    pub(crate) fn line(&mut self, s: String) {
        println!("{s}");
        self.lines.push(s);
    }

    pub(crate) fn value(&mut self, key: &str, v: f64) {
        self.values.push((key.to_string(), v));
    }

    /// Runs `f` `RUNS` times (after one untimed warm-up run when `warm`); returns the best
    /// wall time, the best on-CPU time of this thread, all wall times and the last result.
    pub(crate) fn time<R>(&mut self, warm: bool, mut f: impl FnMut() -> R) -> Timing<R> {
        if warm {
            black_box(f());
        }
        let mut walls = Vec::new();
        let (mut best_cpu, mut best_proc) = (f64::INFINITY, f64::INFINITY);
        let mut out = None;
        let secs = |a: Option<u64>, b: Option<u64>| match (a, b) {
            (Some(a), Some(b)) => b.saturating_sub(a) as f64 * 1e-9,
            _ => f64::INFINITY,
        };
        for _ in 0..RUNS {
            let (c0, p0) = (cpu_ns(THREAD_CPU), cpu_ns(PROCESS_CPU));
            let t0 = Instant::now();
            let r = f();
            walls.push(t0.elapsed().as_secs_f64());
            best_proc = best_proc.min(secs(p0, cpu_ns(PROCESS_CPU)));
            best_cpu = best_cpu.min(secs(c0, cpu_ns(THREAD_CPU)));
            out = Some(black_box(r));
        }
        Timing {
            wall: walls.iter().cloned().fold(f64::INFINITY, f64::min),
            cpu: best_cpu,
            proc_cpu: best_proc,
            walls,
            out: out.expect("RUNS > 0"),
        }
    }

    /// Explicit Mrays/s of `f` (which returns a count shown as `[count/n]`) over `n` rays.
    pub(crate) fn rays(&mut self, key: &str, n: usize, mut f: impl FnMut() -> usize) -> f64 {
        if !self.explicit {
            return 0.0;
        }
        let load = loadavg();
        let t = self.time(false, &mut f);
        let rate = n as f64 / t.wall / 1e6;
        let cpu_rate = n as f64 / t.cpu / 1e6;
        let all: Vec<String> = t
            .walls
            .iter()
            .map(|w| format!("{:.3}", n as f64 / w / 1e6))
            .collect();
        self.line(format!(
            "{key}: {rate:.3} Mrays/s ({:.0} ns/ray), on-CPU {cpu_rate:.3} Mrays/s (runs: {}) \
             [{}/{n}] (loadavg {load})",
            1e3 / rate,
            all.join(", "),
            t.out
        ));
        self.value(&format!("{key}_mrays"), rate);
        self.value(&format!("{key}_cpu_mrays"), cpu_rate);
        rate
    }

    /// Explicit ns per call of `f`, which makes `calls` calls per run: `(wall, on-CPU)`.
    pub(crate) fn ns_per_call(
        &mut self,
        key: &str,
        calls: usize,
        mut f: impl FnMut() -> f32,
    ) -> (f64, f64) {
        if !self.explicit {
            return (0.0, 0.0);
        }
        let t = self.time(true, &mut f);
        let (ns, cpu) = (t.wall * 1e9 / calls as f64, t.cpu * 1e9 / calls as f64);
        self.value(&format!("{key}_ns"), ns);
        self.value(&format!("{key}_cpu_ns"), cpu);
        (ns, cpu)
    }
}

/// The result of [`Report::time`].
pub(crate) struct Timing<R> {
    /// Best wall time (s).
    pub(crate) wall: f64,
    /// Best on-CPU time of the calling thread (s; infinite if unknown).
    pub(crate) cpu: f64,
    /// Best CPU time of the whole process, all threads (s; infinite if unknown).
    pub(crate) proc_cpu: f64,
    /// All wall times (s).
    pub(crate) walls: Vec<f64>,
    /// The last run's result.
    pub(crate) out: R,
}

/// `CLOCK_THREAD_CPUTIME_ID`: CPU time of the calling thread.
pub(crate) const THREAD_CPU: i32 = 3;
/// `CLOCK_PROCESS_CPUTIME_ID`: CPU time of all threads of the process.
pub(crate) const PROCESS_CPU: i32 = 2;

/// CPU time in ns of `clock` (Linux `clock_gettime`). Unlike wall time it does not count the
/// time spent waiting for a core while other processes run, so it is the steadier figure on a
/// shared machine (it still includes their effect on the shared caches and memory).
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
pub(crate) fn cpu_ns(clock: i32) -> Option<u64> {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid `struct timespec` (two 64-bit fields on 64-bit Linux).
    let rc = unsafe { clock_gettime(clock, &mut ts) };
    (rc == 0).then(|| ts.sec as u64 * 1_000_000_000 + ts.nsec as u64)
}

#[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
pub(crate) fn cpu_ns(_clock: i32) -> Option<u64> {
    None
}

pub(crate) fn out_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("veach-bench")
}

/// A criterion group for one long routine per iteration (≈ `secs` / 10 seconds): 10 flat
/// samples.
pub(crate) fn slow_group<'a>(
    c: &'a mut Criterion,
    name: &str,
    secs: u64,
) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(secs));
    g
}

/// A criterion group for short routines (≈ 10 µs – 10 ms per iteration).
pub(crate) fn fast_group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    g
}
