cmake_minimum_required(VERSION 3.18)
project(nco VERSION 0.1.0 LANGUAGES CXX)

# nco: neural vehicle-routing solvers (MTPOMO, MVMoE, ReLD, RouteFinder, CaDA) with the
# PRE / FGE / CARM decoder query strategies, on LibTorch (CPU).
#
# Library layering (each links only those above it in this list):
#   nco_core      torch-free: errors, strings, YAML config engine, atomic files, CSV
#   nco_io        torch-free: pickle, zip, npy/npz, VRPLIB, Solomon readers and writers; PNG figures
#   nco_problem   torch-free: variants/protocols, host-side instance sets, dataset formats
#   nco_run_config torch-free: the schema of run configurations, evaluation suites, gap arithmetic
#   nco_sweep_plan torch-free: sweep files, point states, sweep reports and statistics, process pool
#   nco_solver    torch-free: the classical solvers (SISR, HGS) with the env's rules as its feasibility judge
#   nco_envs      torch: batched instances, generators, the environment, augmentation, checker
#   nco_models    torch: blocks, encoders, query strategies, decoders, backbones, policy, checkpoints
#   nco_train     torch: the trainer, the evaluator, the analyses (nco-analyze)
# Apps in apps/ are thin CLIs over these.

option(NCO_BUILD_TESTS "Build the Catch2 test suite" ON)
option(NCO_USE_PCH "Precompile <torch/torch.h> once and reuse it in every torch target" ON)
option(NCO_FUZZ "Build only the torch-free libraries and the libFuzzer targets (needs clang)" OFF)
option(NCO_FUZZ_TORCH "With NCO_FUZZ: build the torch libraries too, for the checkpoint fuzz target only" OFF)
option(NCO_WITH_TCMALLOC "Link tcmalloc into executables (glibc malloc page-faults on large tensors)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -g1: line tables only; keeps debug builds of torch TUs small.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -g1 -DNDEBUG")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(NCO_WARNINGS -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)

if(NCO_FUZZ)
  # Coverage instrumentation and sanitizers for the torch-free libraries the fuzzers drive.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(yaml-cpp REQUIRED)
find_package(ZLIB REQUIRED)

# ---------------------------------------------------------------- torch-free libraries
add_library(nco_core STATIC
  src/core/atomic_file.cpp
  src/core/config.cpp
  src/core/csv.cpp
  src/core/json_line.cpp
  src/core/memory.cpp
  src/core/sha256.cpp
  src/core/strings.cpp)
target_include_directories(nco_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(nco_core PUBLIC yaml-cpp)
target_compile_options(nco_core PRIVATE ${NCO_WARNINGS})

add_library(nco_io STATIC
  src/io/binary.cpp
  src/io/canvas.cpp
  src/io/gzip.cpp
  src/io/npy.cpp
  src/io/pickle_reader.cpp
  src/io/pickle_writer.cpp
  src/io/png.cpp
  src/io/solomon.cpp
  src/io/torch_archive.cpp
  src/io/vrplib.cpp
  src/io/zip.cpp)
target_link_libraries(nco_io PUBLIC nco_core PRIVATE ZLIB::ZLIB)
target_compile_options(nco_io PRIVATE ${NCO_WARNINGS})

add_library(nco_problem STATIC
  src/envs/benchmark_files.cpp
  src/envs/dataset.cpp
  src/envs/env_config.cpp
  src/envs/protocol.cpp
  src/envs/instance_set.cpp
  src/envs/mvmoe_files.cpp
  src/envs/rl4co_files.cpp
  src/envs/solutions.cpp
  src/envs/variant.cpp)
target_link_libraries(nco_problem PUBLIC nco_io nco_core)
target_compile_options(nco_problem PRIVATE ${NCO_WARNINGS})

add_library(nco_run_config STATIC
  src/models/catalog.cpp
  src/models/model_config.cpp
  src/train/eval_config.cpp
  src/train/eval_report.cpp
  src/train/gaps.cpp
  src/train/run_config.cpp
  src/train/suites.cpp
  src/train/train_config.cpp)
target_link_libraries(nco_run_config PUBLIC nco_problem nco_solver)
target_compile_options(nco_run_config PRIVATE ${NCO_WARNINGS})

# The torch-free half of nco-sweep: sweep files and their points, point states, the report and
# its statistics, the local process pool and the Slurm script writer.
add_library(nco_sweep_plan STATIC
  src/train/sweep/analysis_report.cpp
  src/train/sweep/point_state.cpp
  src/train/sweep/report.cpp
  src/train/sweep/slurm.cpp
  src/train/sweep/stats.cpp
  src/train/sweep/sweep_file.cpp)
target_link_libraries(nco_sweep_plan PUBLIC nco_run_config)
target_compile_options(nco_sweep_plan PRIVATE ${NCO_WARNINGS})

# The classical solver (nco-solve, nco-eval --improve): torch-free, judged by the protocol rules.
add_library(nco_solver STATIC
  src/solver/hgs.cpp
  src/solver/hgs_individual.cpp
  src/solver/hgs_local_search.cpp
  src/solver/hgs_population.cpp
  src/solver/hgs_split.cpp
  src/solver/method.cpp
  src/solver/problem.cpp
  src/solver/route_rules.cpp
  src/solver/search.cpp
  src/solver/solution.cpp
  src/solver/solve_set.cpp)
target_link_libraries(nco_solver PUBLIC nco_problem)
find_package(Threads REQUIRED)
target_link_libraries(nco_solver PRIVATE Threads::Threads)
target_compile_options(nco_solver PRIVATE ${NCO_WARNINGS})

if(NCO_FUZZ AND NOT NCO_FUZZ_TORCH)
  add_subdirectory(tests/fuzz)
  return()
endif()

# ---------------------------------------------------------------- torch libraries
find_package(Torch REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 QUIET)

add_library(nco_envs STATIC
  src/envs/augment.cpp
  src/envs/checker.cpp
  src/envs/env.cpp
  src/envs/generator.cpp
  src/envs/instance.cpp
  src/envs/rules_mvmoe.cpp
  src/envs/rules_routefinder.cpp)
target_link_libraries(nco_envs PUBLIC nco_problem ${TORCH_LIBRARIES})
target_compile_options(nco_envs PRIVATE ${NCO_WARNINGS})
if(NCO_USE_PCH)
  target_precompile_headers(nco_envs PRIVATE <torch/torch.h>)
endif()

add_library(nco_models STATIC
  src/models/attention_model.cpp
  src/models/backbones/cada.cpp
  src/models/backbones/mtpomo.cpp
  src/models/backbones/mvmoe.cpp
  src/models/backbones/mvmoe_light.cpp
  src/models/backbones/pomo.cpp
  src/models/backbones/reld.cpp
  src/models/backbones/routefinder.cpp
  src/models/batched_gemm.cpp
  src/models/blocked_decoder.cpp
  src/models/blocks.cpp
  src/models/builtins/builtins.cpp
  src/models/cada_model.cpp
  src/models/checkpoint.cpp
  src/models/official_config.cpp
  src/models/decoder.cpp
  src/models/encoder.cpp
  src/models/fast_decoder.cpp
  src/models/features.cpp
  src/models/glimpse.cpp
  src/models/kernels/cpu_isa.cpp
  src/models/kernels/fast_attention.cpp
  src/models/kernels/masked_softmax.cpp
  src/models/model.cpp
  src/models/moe.cpp
  src/models/policy.cpp
  src/models/query.cpp
  src/models/query/carm.cpp
  src/models/query/concat.cpp
  src/models/query/node_split_linear.cpp
  src/models/query/post_linear.cpp
  src/models/query/pre_linear.cpp
  src/models/routefinder_model.cpp
  src/models/row_argmax.cpp
  src/models/saved_activations.cpp
  src/models/transformer.cpp)
target_link_libraries(nco_models PUBLIC nco_envs nco_run_config)
# The glimpse's one-pass masked softmax uses ATen's AVX2 vector code (and SLEEF, as ATen does), so
# that its bits are torch's; it is compiled for AVX2 alone, without the precompiled header, and the
# glimpse checks at run time that it matches before using it. Elsewhere it compiles to a stub.
find_library(SLEEF_LIB sleef)
if(SLEEF_LIB AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/models/kernels/masked_softmax.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON
    COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off"
    COMPILE_DEFINITIONS "CPU_CAPABILITY=AVX2;CPU_CAPABILITY_AVX2")
  target_link_libraries(nco_models PRIVATE ${SLEEF_LIB})
else()
  message(STATUS "libsleef not found: the glimpse uses torch's separate softmax (install libsleef-dev)")
  set_source_files_properties(src/models/kernels/masked_softmax.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()

# nco's own decoder arithmetic (eval.fast_attention) is AVX-512 code with no torch headers; the
# CPU is checked at run time before it runs, and a compiler without the flags builds a stub (GCC 12's
# own AVX-512 reduction intrinsics trip -Wmaybe-uninitialized, hence the flag).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx512f -mavx512dq" NCO_HAVE_AVX512_FLAGS)
if(NCO_HAVE_AVX512_FLAGS AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/models/kernels/fast_attention.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mfma;-Wno-maybe-uninitialized")
else()
  set_source_files_properties(src/models/kernels/fast_attention.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()

add_library(nco_train STATIC
  src/train/analysis/analyze_run.cpp
  src/train/analysis/heatmap.cpp
  src/train/analysis/mask_stats.cpp
  src/train/analysis/similarity.cpp
  src/train/thread_layout.cpp
  src/train/bench/flop_counter.cpp
  src/train/bench/op_profiler.cpp
  src/train/bench/workloads.cpp
  src/train/eval_run.cpp
  src/train/evaluator.cpp
  src/train/metrics.cpp
  src/train/progress.cpp
  src/train/reward_normalizer.cpp
  src/train/run_dir.cpp
  src/train/signals.cpp
  src/train/solver_replay.cpp
  src/train/sweep/local_runner.cpp
  src/train/sweep/point_runner.cpp
  src/train/light_eval_shards.cpp
  src/train/train_step.cpp
  src/train/trainer.cpp
  src/train/training_checkpoint.cpp
  src/train/distributed.cpp
  src/train/launcher.cpp)
target_link_libraries(nco_train PUBLIC spdlog::spdlog)
target_link_libraries(nco_train PUBLIC nco_models nco_sweep_plan nco_solver)

# Every other torch target reuses the one precompiled header of nco_envs (one .gch, not one per target).
function(nco_torch_target target)
  target_compile_options(${target} PRIVATE ${NCO_WARNINGS})
  if(NCO_USE_PCH)
    target_precompile_headers(${target} REUSE_FROM nco_envs)
  endif()
endfunction()
nco_torch_target(nco_models)
nco_torch_target(nco_train)
if(NCO_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

set(NCO_MALLOC_LIBS "")
if(NCO_WITH_TCMALLOC)
  find_library(TCMALLOC_LIB NAMES tcmalloc_minimal tcmalloc)
  if(TCMALLOC_LIB)
    set(NCO_MALLOC_LIBS ${TCMALLOC_LIB})
  else()
    message(WARNING "tcmalloc not found: large tensors will page-fault on every decoding step "
                    "(install libgoogle-perftools-dev, see scripts/setup.sh)")
  endif()
endif()

add_library(nco_app STATIC apps/app_common.cpp)
target_include_directories(nco_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nco_app PUBLIC nco_train spdlog::spdlog)
nco_torch_target(nco_app)

function(nco_app name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE nco_app ${NCO_MALLOC_LIBS})
  nco_torch_target(${name})
endfunction()

nco_app(nco-gen apps/nco_gen.cpp)
nco_app(nco-check apps/nco_check.cpp)
nco_app(nco-bench apps/nco_bench.cpp)
nco_app(nco-import apps/nco_import.cpp)
nco_app(nco-train apps/nco_train.cpp)
nco_app(nco-eval apps/nco_eval.cpp)
nco_app(nco-sweep apps/nco_sweep.cpp)
nco_app(nco-analyze apps/nco_analyze.cpp)
nco_app(nco-solve apps/nco_solve.cpp)

if(NCO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
