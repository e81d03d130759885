# The sandbox and bad inputs (docs/security.md): the sandbox's unit tests, the bad-input
# corpus (one ctest test running every case), and the output checks (byte-identical reruns,
# pipes, unwritable paths).
add_executable(test_sandbox ${CMAKE_SOURCE_DIR}/tests/unit/test_sandbox.c)
target_link_libraries(test_sandbox PRIVATE ah_cli PkgConfig::CMOCKA)
target_include_directories(test_sandbox PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit ${LUA_INCLUDE_DIR})
add_test(NAME unit_sandbox COMMAND test_sandbox)

add_test(NAME bad_inputs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_cases.sh $<TARGET_FILE:airhybrid>
          ${CMAKE_CURRENT_SOURCE_DIR}/cases 40)

add_test(NAME outputs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/outputs.sh $<TARGET_FILE:airhybrid>
          ${CMAKE_SOURCE_DIR})

# the budgets are CPU time, but a loaded machine still stretches wall time
set_tests_properties(unit_sandbox bad_inputs outputs PROPERTIES TIMEOUT 600)
