// Process memory figures for benchmarks and evaluation reports.
#pragma once

namespace nco {

/// Peak resident set size of this process so far, in bytes (getrusage's ru_maxrss).
double peak_rss_bytes();

}  // namespace nco
