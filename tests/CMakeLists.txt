find_package(Catch2 REQUIRED)
find_package(nlohmann_json REQUIRED)  # reads the golden JSON fixtures
include(Catch)

# One Catch2 main, compiled once; torch tests take the one that first fills the model catalog
# with the built-in backbones and strategies (models/builtins) and makes the kernels
# single-threaded (runtime/thread_layout.h), as every app does.
add_library(nco_test_main OBJECT support/catch_main.cpp)
target_link_libraries(nco_test_main PUBLIC Catch2::Catch2)
add_library(nco_test_main_models OBJECT support/catch_main_models.cpp)
target_link_libraries(nco_test_main_models PUBLIC Catch2::Catch2 nco_models nco_runtime)

set(NCO_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
# The published data and golden outputs, when this checkout sits next to them (tests that need
# them skip with a message otherwise). Override with -DNCO_SHARED_DIR=...
set(NCO_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder with data/ and golden/ of the published datasets")

# Every test is labelled (ctest -L unit: the fast loop; golden: equivalence with the official
# code's outputs; cli: the apps as processes; slow: minutes). A test case whose data or tool is
# missing exits with NCO_SKIP_EXIT, which ctest reports as Skipped (tests/support/skip.h).
function(nco_test name)
  cmake_parse_arguments(T "TORCH" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(T_TORCH)
    add_executable(${name} ${T_SOURCES} $<TARGET_OBJECTS:nco_test_main_models>)
  else()
    add_executable(${name} ${T_SOURCES} $<TARGET_OBJECTS:nco_test_main>)
  endif()
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    NCO_TEST_DATA_DIR="${NCO_TEST_DATA_DIR}"
    NCO_SHARED_DIR="${NCO_SHARED_DIR}"
    NCO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    NCO_BIN_DIR="$<TARGET_FILE_DIR:nco-gen>")
  if(T_TORCH)
    nco_torch_target(${name})
    target_link_libraries(${name} PRIVATE nco_models nco_runtime ${NCO_MALLOC_LIBS})
  else()
    target_compile_options(${name} PRIVATE ${NCO_WARNINGS})
  endif()
  # --warn NoTests: a registered name that matches no test case fails instead of passing empty.
  catch_discover_tests(${name} EXTRA_ARGS --warn NoTests
                       PROPERTIES TIMEOUT 600 LABELS ${T_LABEL} SKIP_RETURN_CODE 77 ENVIRONMENT NCO_SKIP_EXIT=77)
endfunction()

# Test sources mirror src/: tests/<library>/ holds the tests of nco_<library> (tests/apps/ the apps
# as processes, tests/lint/ checks over the whole tree). Binaries group them by what they link
# and how long they take.
# Torch-free: fast to build, no libtorch start-up per test.
nco_test(test_core LABEL unit SOURCES core/test_strings.cpp core/test_json_line.cpp core/test_config.cpp core/test_files.cpp
         lint/test_layering.cpp LIBS nco_core)
nco_test(test_io LABEL unit SOURCES io/test_gzip.cpp io/test_pickle.cpp io/test_npz.cpp io/test_text_formats.cpp io/test_torch_archive.cpp LIBS nco_io)
nco_test(test_problem LABEL unit SOURCES problem/test_variant.cpp problem/test_datasets.cpp config/test_eval_core.cpp LIBS nco_config)

# Torch.
# What the model catalog feeds: a dummy backbone and strategy registered here, every shipped config
# and sweep file checked against the registered names.
nco_test(test_catalog TORCH LABEL unit SOURCES catalog/test_catalog.cpp config/test_configs.cpp sweep/test_sweep.cpp LIBS nco_sweep)
nco_test(test_envs TORCH LABEL unit SOURCES
  envs/test_env_mvmoe.cpp envs/test_env_routefinder.cpp envs/test_env_golden.cpp envs/test_generator.cpp
  envs/test_rollouts.cpp envs/test_checker.cpp
  LIBS nco_envs nlohmann_json::nlohmann_json)
nco_test(test_models TORCH LABEL unit SOURCES models/test_blocks.cpp models/test_models.cpp LIBS nco_models nco_config nlohmann_json::nlohmann_json)
nco_test(test_routefinder_models TORCH LABEL unit SOURCES models/test_routefinder_models.cpp LIBS nco_train)
nco_test(test_fast_paths TORCH LABEL unit SOURCES models/test_fast_paths.cpp models/test_fast_encoder.cpp models/test_factored_decoding.cpp
         models/test_fast_attention.cpp models/test_fast_training.cpp models/test_step_bookkeeping.cpp models/test_row_sampler.cpp models/test_row_gather.cpp
         models/test_mixture_pointer.cpp
         bench/test_op_profile.cpp
         LIBS nco_bench)
nco_test(test_solver TORCH LABEL unit SOURCES solver/test_solver.cpp solver/test_hgs.cpp solver/test_hgs_population.cpp solver/test_budget_clock.cpp LIBS nco_envs nco_solver)
nco_test(test_search TORCH LABEL unit SOURCES search/test_sgbs.cpp search/test_eas.cpp LIBS nco_search nco_runtime)
nco_test(test_search_golden TORCH LABEL golden SOURCES search/test_sgbs_golden.cpp LIBS nco_search nlohmann_json::nlohmann_json)
nco_test(test_analysis TORCH LABEL unit SOURCES analysis/test_analysis.cpp LIBS nco_analysis nco_train)
nco_test(test_distributed TORCH LABEL unit SOURCES train/test_distributed.cpp LIBS nco_train)
nco_test(test_train TORCH LABEL slow SOURCES train/test_train.cpp LIBS nco_train)
nco_test(test_golden_models TORCH LABEL golden SOURCES models/test_golden_models.cpp LIBS nco_models nco_config nlohmann_json::nlohmann_json)
nco_test(test_env_routefinder_golden TORCH LABEL golden SOURCES envs/test_env_routefinder_golden.cpp LIBS nco_envs nlohmann_json::nlohmann_json)
nco_test(test_rl4co_golden_models TORCH LABEL golden SOURCES models/test_rl4co_golden_models.cpp LIBS nco_models nco_config nlohmann_json::nlohmann_json)
nco_test(test_train_step_golden TORCH LABEL golden SOURCES train/test_train_step_golden.cpp LIBS nco_train nlohmann_json::nlohmann_json)
nco_test(test_reference TORCH LABEL golden SOURCES envs/test_reference_solutions.cpp LIBS nco_envs nlohmann_json::nlohmann_json)
nco_test(test_cli LABEL cli SOURCES apps/test_cli.cpp LIBS nco_problem)
add_dependencies(test_cli nco-gen nco-check nco-import nco-train nco-eval nco-bench nco-analyze nco-solve nco-sweep)
nco_test(test_sweep_cli LABEL cli SOURCES sweep/test_sweep_cli.cpp LIBS nco_core)
add_dependencies(test_sweep_cli nco-sweep)
nco_test(test_eval TORCH LABEL slow SOURCES eval/test_eval.cpp LIBS nco_eval nco_train nlohmann_json::nlohmann_json)

# Every fuzz target replays its kept corpus (tests/fuzz/corpus), label unit.
add_subdirectory(fuzz)

# nco-sweep's Slurm job array on a real single-node cluster the test starts (SKIPPED, exit 77,
# where Slurm is not installed: scripts/setup.sh --tests installs it).
add_test(NAME sweep_slurm_single_node_cluster
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/sweep_on_slurm.sh $<TARGET_FILE_DIR:nco-sweep> ${CMAKE_SOURCE_DIR}
                 ${NCO_TEST_DATA_DIR})
set_tests_properties(sweep_slurm_single_node_cluster
                     PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS cli)

# The solver benchmark's script (scripts/solver_vs_pyvrp.sh) on the bundled RouteFinder slices:
# --only, the per-instance and check files, resuming, and the summary table made from them.
add_test(NAME solver_benchmark_script
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/solver/solver_vs_pyvrp.sh $<TARGET_FILE_DIR:nco-solve> ${CMAKE_SOURCE_DIR}
                 ${NCO_TEST_DATA_DIR})
set_tests_properties(solver_benchmark_script PROPERTIES TIMEOUT 300 LABELS cli)

# Every committed results/ directory regenerates its report byte for byte from its committed
# files alone, and its tables recompute from the per-instance files (tests/results/).
add_test(NAME committed_results_reproduce
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/results/check_committed.sh $<TARGET_FILE_DIR:nco-sweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(committed_results_reproduce PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS cli)

# The instruction-set-specific kernel units instantiate nothing of shared headers (tests/lint/).
add_test(NAME lint_kernel_units_define_no_weak_symbols
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lint/kernel_unit_symbols.sh $<TARGET_OBJECTS:nco_models>
         COMMAND_EXPAND_LISTS)
set_tests_properties(lint_kernel_units_define_no_weak_symbols PROPERTIES SKIP_RETURN_CODE 77 LABELS unit)

# The golden models' greedy tours (and MTPOMO's x8 scores) with fast attention at AVX2 + FMA (the AVX-512 machine's
# own run covers AVX-512): NCO_ISA caps the instruction set, so this runs the AVX2 kernels here,
# in the fast modes alone.
add_test(NAME golden_models_fast_attention_avx2 COMMAND test_golden_models "greedy multi-start*,*: MTPOMO")
set_tests_properties(golden_models_fast_attention_avx2 PROPERTIES LABELS golden TIMEOUT 900
                     ENVIRONMENT "NCO_ISA=avx2;NCO_TEST_FAST_MODES_ONLY=1;NCO_SKIP_EXIT=77" SKIP_RETURN_CODE 77)
# The official training steps with the glimpse's fused forward and backward at AVX2 + FMA (the
# backward gives the AVX-512 unit's bits, tests/models/test_fast_training.cpp; the forward its own).
add_test(NAME train_step_golden_fast_attention_avx2 COMMAND test_train_step_golden)
set_tests_properties(train_step_golden_fast_attention_avx2 PROPERTIES LABELS golden TIMEOUT 900
                     ENVIRONMENT "NCO_ISA=avx2;NCO_SKIP_EXIT=77" SKIP_RETURN_CODE 77)
