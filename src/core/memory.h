// Process memory figures for benchmarks and evaluation reports.
#pragma once

namespace nco {

/// Peak resident set size of this process, in bytes: since the last reset_peak_rss() where the
/// kernel supports resetting it (Linux's VmHWM), else since the process started (ru_maxrss).
double peak_rss_bytes();

/// Starts a new peak (writes 5 to /proc/self/clear_refs), so that one process can report the
/// peak of each of several workloads. Returns false where the kernel does not allow it; the
/// peak then keeps counting from the process start.
bool reset_peak_rss();

}  // namespace nco
