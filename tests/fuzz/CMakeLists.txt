# The libFuzzer targets (AH_FUZZ=ON, clang; docs/security.md): (a) the CSV cycle reader, (b) the
# scenario loader, (c) the strategy-decision path.  Seeds: tests/fuzz/corpus_* plus the shipped
# scenarios and the bad-input corpus (see .ci/run).
foreach(t csv scenario decision)
  add_executable(fuzz_${t} fuzz_${t}.c)
  target_link_libraries(fuzz_${t} PRIVATE ah_cli)
  target_include_directories(fuzz_${t} PRIVATE ${LUA_INCLUDE_DIR})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${t} PRIVATE AH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
