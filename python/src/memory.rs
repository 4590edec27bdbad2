//! Runs larger than memory, refused before they start: a run keeps every column of
//! every sample (`8 · columns · samples` bytes), and a run whose columns cannot fit in
//! what this process may use would otherwise end in an allocation failure half-way (the
//! columns themselves are allocated fallibly, `recorder.rs`, and become `MemoryError`;
//! this check says why up front and names the fields to change).
//!
//! What the process may use is the least of: the machine's memory (`MemTotal` of
//! `/proc/meminfo`), the cgroup's limit (`memory.max`, a container's or a Slurm job's),
//! and what is left of the address-space limit (`ulimit -v`, `RLIMIT_AS`) after what the
//! process has mapped already (`/proc/self/statm`). Where none of these can be read (not
//! Linux), nothing is refused up front.

use crate::errors;
use pyo3::prelude::*;
use sedof_core::scenario::{Issue, Scenario};

/// Bytes this process may still use for columns, and what sets the bound.
pub fn budget() -> Option<(u64, &'static str)> {
    let mut best: Option<(u64, &'static str)> = None;
    let mut consider = |bytes: Option<u64>, what: &'static str| {
        if let Some(b) = bytes {
            if best.is_none_or(|(x, _)| b < x) {
                best = Some((b, what));
            }
        }
    };
    consider(mem_total(), "the machine's memory");
    consider(cgroup_limit(), "the cgroup's memory limit (memory.max)");
    consider(address_space_left(), "what is left of the address-space limit (ulimit -v)");
    best
}

fn mem_total() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn cgroup_limit() -> Option<u64> {
    std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok()?.trim().parse().ok()
}

fn address_space_left() -> Option<u64> {
    let mut lim = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes the one struct it is given.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) } != 0 || lim.rlim_cur == libc::RLIM_INFINITY {
        return None;
    }
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().next()?.parse().ok()?;
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    let page = u64::try_from(page).ok().filter(|p| *p > 0)?;
    // rlim_t is u64 on Linux but not on every platform.
    #[allow(clippy::unnecessary_cast)]
    let limit = lim.rlim_cur as u64;
    Some(limit.saturating_sub(pages.saturating_mul(page)))
}

/// Bytes as a short text (`7.52 GB`).
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= 1e9 {
        format!("{:.2} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}

/// Refuses a run whose kept columns (`columns` float64 values per sample) would not fit:
/// a `ScenarioError` naming `duration` and `output.rate`, the bytes and the bound.
pub fn check(py: Python<'_>, origin: &str, scenario: &Scenario, columns: usize) -> PyResult<()> {
    let Some((budget, what)) = budget() else { return Ok(()) };
    let samples = scenario.sample_count();
    let bytes = samples.saturating_mul(columns as u64).saturating_mul(8);
    if bytes <= budget {
        return Ok(());
    }
    let (duration, rate) = (scenario.duration(), scenario.output().rate);
    let rule = format!(
        "{samples} samples (duration · output.rate = {duration} s · {rate} /s) of {columns} float64 columns take {}, \
         more than {} ({what}); shorten duration, lower output.rate, or keep no samples (outputs=\"summary\")",
        human(bytes),
        human(budget)
    );
    let problems = [
        Issue { path: "duration".into(), value: format!("{duration}"), rule: rule.clone() },
        Issue { path: "output.rate".into(), value: format!("{rate}"), rule: rule.clone() },
    ];
    Err(errors::with_problems(py, format!("{origin}: {rule}"), &problems))
}
