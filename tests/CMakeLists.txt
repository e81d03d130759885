# Unit tests (cmocka), one executable per module, each registered with ctest.
set(AH_UNIT_TESTS cycles load physics trace sim)
foreach(t ${AH_UNIT_TESTS})
  add_executable(test_${t} unit/test_${t}.c)
  target_link_libraries(test_${t} PRIVATE ahcore PkgConfig::CMOCKA)
  add_test(NAME unit_${t} COMMAND test_${t})
endforeach()
if(AH_PLOT)
  add_executable(test_plot unit/test_plot.c)
  target_link_libraries(test_plot PRIVATE ahplot PkgConfig::CMOCKA)
  add_test(NAME unit_plot COMMAND test_plot)
  set_tests_properties(unit_plot PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()

add_executable(test_report unit/test_report.c)
target_link_libraries(test_report PRIVATE ahapp PkgConfig::CMOCKA)
add_test(NAME unit_report COMMAND test_report)

# Where the reference driving cycles live (a sibling of the project; tests skip without it).
set(AH_CYCLES_DIR "${CMAKE_SOURCE_DIR}/../shared/cycles" CACHE PATH "reference cycle CSVs")

# Lua tests: run by the program itself, sandboxed, with the reference cycles readable.
file(GLOB AH_LUA_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lua/test_*.lua)
foreach(f ${AH_LUA_TESTS})
  get_filename_component(n ${f} NAME_WE)
  add_test(NAME lua_${n} COMMAND airhybrid lua --cycles ${AH_CYCLES_DIR} ${f} ${AH_CYCLES_DIR})
endforeach()

# Lua tests that need the full standard library (they write files): run with --trust.
file(GLOB AH_LUA_TRUSTED CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lua_trusted/test_*.lua)
foreach(f ${AH_LUA_TRUSTED})
  get_filename_component(n ${f} NAME_WE)
  add_test(NAME lua_trusted_${n} COMMAND airhybrid lua --trust ${f})
endforeach()

# Every test sees the reference data directory.
get_property(AH_ALL_TESTS DIRECTORY PROPERTY TESTS)
set_property(TEST ${AH_ALL_TESTS} APPEND PROPERTY ENVIRONMENT "AH_CYCLES_DIR=${AH_CYCLES_DIR}")
add_executable(test_cli_cycle unit/test_cli_cycle.c)
target_link_libraries(test_cli_cycle PRIVATE ahapp PkgConfig::CMOCKA)
add_test(NAME unit_cli_cycle COMMAND test_cli_cycle)
