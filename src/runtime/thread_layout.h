// How nco uses the cores. The decoding loop is thousands of small tensor operations per step;
// on few cores, splitting each of them over intra-op threads costs more than it gains (measured
// slower with 2 threads than with 1, in nco and in the official code), and Debian's OpenBLAS keeps
// a thread pool of its own whose idle workers spin on a core another worker needs. So every kernel
// runs single-threaded, and the cores are used by independent pieces of work instead: evaluation
// chunks, or the shards of a training batch, each on a worker thread of its own.
#pragma once

#include <cstdint>
#include <functional>

namespace nco::train {

/// `requested` cores, or every core of the machine for 0.
int worker_count(int requested);

/// One intra-op thread for LibTorch and one thread for OpenBLAS (if it is the BLAS; found at
/// run time, so other BLAS builds are left alone). Idempotent.
void use_single_threaded_kernels();

/// OpenBLAS's own thread count (no-op with another BLAS): nco-bench raises it to measure the
/// machine's product rate with every core.
void set_blas_threads(int threads);

/// Runs task(i, worker) for every i in [0, tasks) on `workers` threads (the calling thread is
/// worker 0); each worker takes the next unstarted task. Returns once all have run; if any task
/// threw, rethrows the exception of the lowest-numbered failing task.
void run_tasks(int64_t tasks, int workers, const std::function<void(int64_t task, int worker)>& task);

}  // namespace nco::train
