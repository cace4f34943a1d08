# libFuzzer targets for the readers of untrusted files (build with clang, see scripts/fuzz.sh).
foreach(target fuzz_pickle fuzz_npz fuzz_text_formats fuzz_torch_archive)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE nco_problem)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
