# Fuzz targets for the readers of untrusted files. With NCO_FUZZ (clang; scripts/fuzz.sh) they
# are libFuzzer executables; in every other build each one replays its kept corpus
# (corpus/<name>/: the seeds and what the campaigns found worth keeping) as a unit test.
# SEEDS: folders of bundled test files the replay reads too (the campaigns start from them).
function(nco_fuzz_target name)
  cmake_parse_arguments(F "" "" "LIBS;SEEDS" ${ARGN})
  if(NCO_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${name}_replay fuzz_${name}.cpp replay_main.cpp)
    target_link_libraries(fuzz_${name}_replay PRIVATE ${F_LIBS})
    add_test(NAME fuzz_corpus_${name} COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${F_SEEDS})
    set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS unit TIMEOUT 300)
  endif()
endfunction()

# Torch-free readers: pickle + MVMoE formats, zip/npy + RL4CO formats, VRPLIB and Solomon text,
# PyTorch zip archives.
set(data ${CMAKE_CURRENT_SOURCE_DIR}/../data)
if(NOT NCO_FUZZ_TORCH)
  nco_fuzz_target(pickle LIBS nco_problem SEEDS ${data}/mvmoe/CVRP ${data}/mvmoe/VRPBLTW ${data}/mvmoe/VRPTW)
  nco_fuzz_target(npz LIBS nco_problem)
  nco_fuzz_target(text_formats LIBS nco_problem SEEDS ${data}/cvrplib ${data}/solomon ${data}/reld)
  nco_fuzz_target(torch_archive LIBS nco_problem)
endif()
# The training-checkpoint reader of --resume (needs torch: NCO_FUZZ_TORCH in fuzz builds).
if(TARGET nco_train)
  nco_fuzz_target(checkpoint LIBS nco_train)
endif()
