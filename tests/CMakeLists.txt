# Unit tests (cmocka), one executable per module, each registered with ctest.
set(AH_UNIT_TESTS cycles load physics trace sim energy exergy edges text)
foreach(t ${AH_UNIT_TESTS})
  add_executable(test_${t} unit/test_${t}.c)
  target_link_libraries(test_${t} PRIVATE ah_drive PkgConfig::CMOCKA)
  add_test(NAME unit_${t} COMMAND test_${t})
endforeach()
if(AH_PLOT)
  add_executable(test_svg_compact unit/test_svg_compact.c)
  target_link_libraries(test_svg_compact PRIVATE ah_report PkgConfig::CMOCKA)
  add_test(NAME unit_svg_compact COMMAND test_svg_compact)
  add_executable(test_plot unit/test_plot.c)
  target_link_libraries(test_plot PRIVATE ah_report PkgConfig::CMOCKA)
  add_test(NAME unit_plot COMMAND test_plot)
  set_tests_properties(unit_plot PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()

# The optimiser against exhaustive search (tests/unit/test_optimize.c).
add_executable(test_optimize unit/test_optimize.c)
target_link_libraries(test_optimize PRIVATE ah_optimize PkgConfig::CMOCKA)
add_test(NAME unit_optimize COMMAND test_optimize)

# The cycle formats of FASTSim, VECTO and SUMO, on the samples in tests/formats.
add_executable(test_trace_formats unit/test_trace_formats.c)
target_link_libraries(test_trace_formats PRIVATE ah_drive PkgConfig::CMOCKA)
target_compile_definitions(test_trace_formats PRIVATE AH_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_test(NAME unit_trace_formats COMMAND test_trace_formats)
add_test(NAME formats_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/formats/check_cli.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_CURRENT_SOURCE_DIR}/formats)

add_executable(test_report unit/test_report.c)
target_link_libraries(test_report PRIVATE ah_cli PkgConfig::CMOCKA)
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
add_executable(test_cli_options unit/test_cli_options.c)
target_link_libraries(test_cli_options PRIVATE ah_cli PkgConfig::CMOCKA)
add_test(NAME unit_cli_options COMMAND test_cli_options)
add_executable(test_cli_cycle unit/test_cli_cycle.c)
target_link_libraries(test_cli_cycle PRIVATE ah_cli PkgConfig::CMOCKA)
add_test(NAME unit_cli_cycle COMMAND test_cli_cycle)

# The benchmark (timings, never part of the pass/fail suite): cmake --build build --target bench
add_executable(ahbench EXCLUDE_FROM_ALL bench/bench.c)
target_link_libraries(ahbench PRIVATE ah_cli)
target_compile_definitions(ahbench PRIVATE AH_BENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  AH_BENCH_BINARY="$<TARGET_FILE:airhybrid>")
# The optimiser's benchmark: cmake --build build --target bench_dp (docs/performance.md)
add_executable(bench_dp_exe EXCLUDE_FROM_ALL bench/bench_dp.c)
set_target_properties(bench_dp_exe PROPERTIES OUTPUT_NAME bench_dp)
target_link_libraries(bench_dp_exe PRIVATE ah_cli)
target_compile_definitions(bench_dp_exe PRIVATE AH_BENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_custom_target(bench_dp COMMAND bench_dp_exe DEPENDS bench_dp_exe USES_TERMINAL
  COMMENT "airhybrid optimiser benchmark")
add_custom_target(bench COMMAND ahbench DEPENDS ahbench airhybrid USES_TERMINAL
  COMMENT "airhybrid benchmark")

# The run report, `airhybrid pv` and `airhybrid map --plot`: files, drawn data against the
# CSV, P-V areas against the cycle work.  Fontconfig's leaks are suppressed as for unit_plot.
if(AH_PLOT)
  add_executable(test_report_figures unit/test_report_figures.c)
  target_link_libraries(test_report_figures PRIVATE ah_cli PkgConfig::CMOCKA)
  target_compile_definitions(test_report_figures PRIVATE
    AH_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME unit_report_figures COMMAND test_report_figures)
  set_tests_properties(unit_report_figures PROPERTIES TIMEOUT 300
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()

# The scenario suite (docs/scenarios.md): every scenario's expectations, the reference cycles
# from AH_CYCLES_DIR (skipped, not failed, where it is missing); the runner's own tests
# (fixtures that must pass and must fail, with their exact messages); `cycle-info` against
# SOURCES.md and the CSV layouts.
add_test(NAME scenario_suite COMMAND airhybrid test ${CMAKE_SOURCE_DIR}/scenarios
  --cycles ${AH_CYCLES_DIR} --junit ${CMAKE_CURRENT_BINARY_DIR}/scenario_suite.xml)
# the same in one process: the workers' code under a leak checker (the forked workers _exit)
add_test(NAME scenario_suite_no_fork COMMAND airhybrid test ${CMAKE_SOURCE_DIR}/scenarios
  --cycles ${AH_CYCLES_DIR} --no-fork)
# the strategy author's toolkit under `airhybrid test` (forked workers): issue 13's look-ahead
# case, a strategy reading the resolved cycle with cycle = "wltc_class3b" (skipped, by name,
# without the data directory), and logged signals in the series the predicates see
add_test(NAME strategy_toolkit COMMAND airhybrid test ${CMAKE_CURRENT_SOURCE_DIR}/toolkit
  --cycles ${AH_CYCLES_DIR})
add_test(NAME signals_csv COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/toolkit/check_csv.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_CURRENT_SOURCE_DIR}/toolkit)
# it draws a report: Fontconfig's leaks are suppressed as for unit_plot
set_tests_properties(signals_csv PROPERTIES
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
add_test(NAME scenario_runner COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/check_runner.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_CURRENT_SOURCE_DIR}/scenarios)
# the SAE J1711 correction under `airhybrid test` (issue 13): computed only where something
# reads it, the same figure as `run --json`, compare entries on it (tests/correction)
add_test(NAME test_correction COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/correction/check_correction.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_CURRENT_SOURCE_DIR}/correction)
# the implausible-consumption warning from run, test and airhybrid.run alike, none for a
# normal car (tests/warnings)
add_test(NAME consumption_warning COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/warnings/check_warnings.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_CURRENT_SOURCE_DIR}/warnings ${CMAKE_SOURCE_DIR}/scenarios)
add_test(NAME command_line COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/check_cli.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_SOURCE_DIR})
# `run LIST --report` draws a report: Fontconfig's leaks are suppressed as for unit_plot
set_tests_properties(command_line PROPERTIES
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
add_executable(test_cli_test unit/test_cli_test.c)
target_link_libraries(test_cli_test PRIVATE ah_cli PkgConfig::CMOCKA)
target_compile_definitions(test_cli_test PRIVATE AH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_test(NAME unit_cli_test COMMAND test_cli_test)
set_property(TEST scenario_suite scenario_suite_no_fork scenario_runner unit_cli_test APPEND PROPERTY ENVIRONMENT
  "AH_CYCLES_DIR=${AH_CYCLES_DIR}")

# The layout's rules (docs/layout.md): includes point down, Lua only in src/script/, no I/O and
# no mutable globals in the physics layers.
add_test(NAME layout_rules COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layout/layers.sh
  ${CMAKE_SOURCE_DIR}/src)
# No function over 100 lines without a LONG: comment above it saying why (docs/layout.md);
# long_functions_check: the checker itself on made-up files (an unmarked 101-line function
# fails it).
add_executable(long_functions layout/long_functions.c)
add_test(NAME long_functions COMMAND sh -c "\"$0\" \"$1\"/*/*.c \"$1\"/*/*.h"
  $<TARGET_FILE:long_functions> ${CMAKE_SOURCE_DIR}/src)
add_test(NAME long_functions_check COMMAND sh
  ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_long_functions.sh $<TARGET_FILE:long_functions>)
# PLplot is loaded when a figure is drawn, not linked (src/report/plot_dl.h).
add_test(NAME start_libs COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/layout/start_libs.sh
  $<TARGET_FILE:airhybrid>)

# --set PATH=VALUE: the same result as an edited copy of the file, byte for byte; bad overrides
# with the field's own message (tests/set/check_set.sh).
add_test(NAME set_overrides COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/set/check_set.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_SOURCE_DIR}/scenarios)
set_tests_properties(set_overrides PROPERTIES TIMEOUT 300)

# The Lua module from a stock lua5.4 (tests/rock/check_rock.sh): the build's rock/ module with
# the source tree's Lua files; CI does the same through `luarocks make` (.ci/run).
find_program(AH_LUA54 lua5.4)
if(AH_LUA54 AND TARGET airhybrid_core)
  add_test(NAME rock_module COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/rock/check_rock.sh
    $<TARGET_FILE:airhybrid> ${CMAKE_SOURCE_DIR}/scenarios/paper_hybrid.lua)
  set_tests_properties(rock_module PROPERTIES ENVIRONMENT
    "LUA_PATH=${CMAKE_SOURCE_DIR}/lua/?.lua\;${CMAKE_SOURCE_DIR}/lua/?/init.lua\;\;;LUA_CPATH=${CMAKE_BINARY_DIR}/rock/?.so\;\;")
endif()

# airhybrid sweep: the same rows for any -j, sharding (merged), resume and after a kill -9;
# refused shards, merges and outputs; the Slurm scripts without sbatch (tests/study).
add_test(NAME sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/check_sweep.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_SOURCE_DIR})
# it draws study reports: Fontconfig's leaks are suppressed as for unit_plot
set_tests_properties(sweep PROPERTIES TIMEOUT 600
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
# runs = "both": the DP optimum beside the rules on each point, at most their fuel within the
# grid's error, its end constraint met, the same as `airhybrid optimize`, -j and shards alike.
add_test(NAME sweep_optimum COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/check_optimum.sh
  $<TARGET_FILE:airhybrid> ${CMAKE_SOURCE_DIR})
# it draws the optimum's report: Fontconfig's leaks are suppressed as for unit_plot
set_tests_properties(sweep_optimum PROPERTIES TIMEOUT 600
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
