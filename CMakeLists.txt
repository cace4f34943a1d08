cmake_minimum_required(VERSION 3.18)
project(nco VERSION 0.1.0 LANGUAGES CXX)

# nco: neural vehicle-routing solvers (MTPOMO, MVMoE, ReLD, RouteFinder, CaDA) with the
# PRE / FGE / CARM decoder query strategies, on LibTorch (CPU).
#
# Each folder of src/ is one library, nco_<folder> (see nco_library below); docs/ARCHITECTURE.md
# draws their link graph and tests/lint/test_layering.cpp holds the build, the includes and that
# picture to the same graph.
# Apps in apps/ are thin CLIs over these.

option(NCO_BUILD_TESTS "Build the Catch2 test suite" ON)
option(NCO_USE_PCH "Precompile the LibTorch headers nco uses once and reuse them in every torch target" ON)
option(NCO_FUZZ "Build only the torch-free libraries and the libFuzzer targets (needs clang)" OFF)
option(NCO_FUZZ_TORCH "With NCO_FUZZ: build the torch libraries too, for the checkpoint fuzz target only" OFF)
option(NCO_UNITY_BUILD "Compile each target's sources in batches of 8 (a unity build): the header work shared by a batch is done once" ON)
option(NCO_WITH_TCMALLOC "Link tcmalloc into executables (glibc malloc page-faults on large tensors)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# A cold build of apps and tests on this project's 2-core machine: 9.5 min as one unit per source,
# 5.8 min in batches of 8 (docs/ARCHITECTURE.md, "Build"). Sources keep their helpers in distinct
# names so that a batch compiles.
if(NCO_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -g1: line tables only; keeps debug builds of torch TUs small.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -g1 -DNDEBUG")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # ccache can reuse results across a precompiled header only with these sloppiness settings; set
  # here, a build from any shell hits the cache (not only scripts/setup.sh's).
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime" ${CCACHE_PROGRAM})
endif()

# LLVM's linker links a torch executable in under half GNU ld's time (2.3 s against 5.0 s for a
# test binary here); the build falls back to the default linker where lld is not installed.
find_program(NCO_LLD ld.lld)
option(NCO_USE_LLD "Link with lld when it is installed" ON)
if(NCO_USE_LLD AND NCO_LLD)
  add_link_options(-fuse-ld=lld)
endif()

set(NCO_WARNINGS -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)

if(NCO_FUZZ)
  # Coverage instrumentation and sanitizers for the torch-free libraries the fuzzers drive.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(yaml-cpp REQUIRED)
find_package(ZLIB REQUIRED)

# ---------------------------------------------------------------- libraries
# Each folder of src/ is one library of the same name (nco_<folder>), built from every .cpp under
# it; a library links only those it names, all of them earlier in this file.
function(nco_library name)
  cmake_parse_arguments(L "TORCH" "" "LINKS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(nco_${name} STATIC ${sources})
  target_include_directories(nco_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(nco_${name} PUBLIC ${L_LINKS})
  target_compile_options(nco_${name} PRIVATE ${NCO_WARNINGS})
endfunction()

nco_library(core LINKS yaml-cpp)
nco_library(io LINKS nco_core)
target_link_libraries(nco_io PRIVATE ZLIB::ZLIB)
nco_library(problem LINKS nco_io)
find_package(Threads REQUIRED)
nco_library(solver LINKS nco_problem)
target_link_libraries(nco_solver PRIVATE Threads::Threads)
nco_library(catalog LINKS nco_problem)
nco_library(config LINKS nco_catalog nco_solver)

if(NCO_FUZZ AND NOT NCO_FUZZ_TORCH)
  add_subdirectory(tests/fuzz)
  return()
endif()

find_package(Torch REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 QUIET)

# Every torch target reuses the one precompiled header of nco_envs (one .gch, not one per target):
# the LibTorch headers nco's sources include, never the <torch/torch.h> umbrella. GCC replays a
# header's template instantiations in every translation unit even from a precompiled header;
# for <torch/torch.h> (all of nn, data loaders, optimizers, JIT) that is 9 CPU-s per unit that
# uses nothing of it, for this set 3 (measured with an empty unit). Sources include what they use.
set(NCO_TORCH_PCH <torch/types.h> <torch/utils.h> <torch/autograd.h> <torch/nn/module.h> <torch/nn/modules/linear.h>
    <torch/nn/modules/container/modulelist.h> <torch/optim/adam.h> <torch/serialize.h>)
function(nco_torch_target target)
  target_compile_options(${target} PRIVATE ${NCO_WARNINGS})
  if(NCO_USE_PCH)
    if(target STREQUAL "nco_envs")
      target_precompile_headers(${target} PRIVATE ${NCO_TORCH_PCH})
    else()
      target_precompile_headers(${target} REUSE_FROM nco_envs)
    endif()
  endif()
endfunction()

nco_library(envs LINKS nco_problem ${TORCH_LIBRARIES})
nco_torch_target(nco_envs)
nco_library(models LINKS nco_envs nco_catalog)
nco_torch_target(nco_models)
# The glimpse's one-pass masked softmax uses ATen's AVX2 vector code (and SLEEF, as ATen does), so
# that its bits are torch's; it is compiled for AVX2 alone, without the precompiled header, and the
# glimpse checks at run time that it matches before using it. Elsewhere it compiles to a stub.
find_library(SLEEF_LIB sleef)
if(SLEEF_LIB AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/models/kernels/masked_softmax.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON
    COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off"
    COMPILE_DEFINITIONS "CPU_CAPABILITY=AVX2;CPU_CAPABILITY_AVX2")
  target_link_libraries(nco_models PRIVATE ${SLEEF_LIB})
else()
  message(STATUS "libsleef not found: the glimpse uses torch's separate softmax (install libsleef-dev)")
  set_source_files_properties(src/models/kernels/masked_softmax.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
endif()

# nco's own decoder arithmetic (eval.fast_attention) is vector code with no torch headers; the
# CPU is checked at run time before it runs, and a compiler without the flags builds a stub (GCC 12's
# own AVX-512 reduction intrinsics trip -Wmaybe-uninitialized, hence the flag).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx512f -mavx512dq" NCO_HAVE_AVX512_FLAGS)
if(NCO_HAVE_AVX512_FLAGS AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/models/kernels/fast_attention.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON
    COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mfma;-ffp-contract=fast;-Wno-maybe-uninitialized")
else()
  set_source_files_properties(src/models/kernels/fast_attention.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
endif()
# The sampler's first pass (models/kernels/sampler_scan.h), vectorised by the compiler for each
# instruction set (-O3 -fno-trapping-math: without them GCC keeps the loop scalar, as it may not
# compute both sides of a select whose division could trap); chosen at run time likewise.
if(NCO_HAVE_AVX512_FLAGS AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/models/kernels/sampler_scan_avx512.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON COMPILE_OPTIONS "-O3;-fno-trapping-math;-mavx512f;-mavx512dq;-mfma")
else()
  set_source_files_properties(src/models/kernels/sampler_scan_avx512.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
endif()
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/models/kernels/sampler_scan_avx2.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON COMPILE_OPTIONS "-O3;-fno-trapping-math;-mavx2;-mfma")
else()
  set_source_files_properties(src/models/kernels/sampler_scan_avx2.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
endif()
set_source_files_properties(src/models/kernels/sampler_scan.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON COMPILE_OPTIONS "-O3;-fno-trapping-math")
# The same kernels for AVX2 + FMA CPUs (the instruction set is checked at run time likewise).
# Both units contract a * b + c into one FMA (-ffp-contract=fast, GCC's default for C++, stated):
# the glimpse backward they share gives the same bits in both only so.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/models/kernels/fast_attention_avx2.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
else()
  set_source_files_properties(src/models/kernels/fast_attention_avx2.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
endif()

nco_library(search LINKS nco_models)
nco_torch_target(nco_search)
nco_library(runtime LINKS nco_core spdlog::spdlog ${TORCH_LIBRARIES})
nco_torch_target(nco_runtime)
nco_library(eval LINKS nco_search nco_config nco_solver nco_runtime)
nco_torch_target(nco_eval)
nco_library(train LINKS nco_eval nco_runtime)
nco_torch_target(nco_train)
nco_library(analysis LINKS nco_eval)
nco_torch_target(nco_analysis)
nco_library(sweep LINKS nco_train nco_analysis)
nco_torch_target(nco_sweep)
nco_library(bench LINKS nco_train)
nco_torch_target(nco_bench)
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
target_link_libraries(nco_app PUBLIC nco_sweep nco_bench spdlog::spdlog)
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
