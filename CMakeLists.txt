cmake_minimum_required(VERSION 3.18)
project(airhybrid VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(AH_WERROR "Treat warnings as errors" OFF)
option(AH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AH_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(AH_ROCK "Build only the Lua module airhybrid.core and install it with the Lua files into \
AH_ROCK_LIBDIR and AH_ROCK_LUADIR (LuaRocks: airhybrid-dev-1.rockspec)" OFF)
# The layers are position-independent so that they link into the Lua module as well as the
# program (docs/install.md, "From a stock Lua").
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# PLplot is required: the figures are part of every build (AH_PLOT stays for the test lists).
set(AH_PLOT ON)

set(AH_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wundef -Wwrite-strings
    -Wmissing-prototypes -Wstrict-prototypes)
if(AH_WERROR)
  list(APPEND AH_WARNINGS -Werror)
endif()
add_compile_options(${AH_WARNINGS})
add_compile_definitions(_POSIX_C_SOURCE=200809L)
if(AH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# AH_FUZZ: every library is built with libFuzzer's coverage and ASan + UBSan (clang only);
# the fuzz targets themselves are defined in tests/fuzz (docs/security.md).
if(AH_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "AH_FUZZ needs clang (cmake -DCMAKE_C_COMPILER=clang -DAH_FUZZ=ON)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Lua 5.4 EXACT REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
if(NOT AH_ROCK)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
endif()
if(AH_PLOT)
  pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
endif()

# One library per layer of src/ (docs/layout.md), bottom up.  Each links the layers below it
# and exports only its own folder, so an include that points up does not compile;
# tests/layers.sh checks the rest of the rules (Lua only in script/, no I/O in the physics).
function(ah_layer name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.c)
  list(FILTER sources EXCLUDE REGEX "/main\\.c$")
  add_library(ah_${name} STATIC ${sources})
  target_include_directories(ah_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src/${name})
  target_link_libraries(ah_${name} PUBLIC ${ARGN})
endfunction()

# The physics: pure functions over plain structs, no Lua, no I/O.
ah_layer(base m)
# The version and the git revision (base/version.h), regenerated at every build.
set(AH_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(ah_version_header
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${AH_GENERATED_DIR}/ah_version.h
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${AH_GENERATED_DIR}/ah_version.h
  COMMENT "" VERBATIM)
add_dependencies(ah_base ah_version_header)
target_include_directories(ah_base PRIVATE ${AH_GENERATED_DIR})
ah_layer(engine ah_base)
ah_layer(drive ah_engine)
# The optimiser: dynamic programming over the drive model (pure; its stage loop may use threads).
find_package(Threads REQUIRED)
ah_layer(optimize ah_drive Threads::Threads)
# Outputs: tables, JSON, CSV, figures (PLplot), HTML.
# PLplot is not linked: src/report/plot_dl.c loads it when the first figure is drawn, so a
# run that draws none does not map its dozen libraries at start-up (docs/performance.md).
# Only its headers are used at build time; the soname comes from the library found.
ah_layer(report ah_optimize PkgConfig::JANSSON ${CMAKE_DL_LIBS} Threads::Threads)
target_include_directories(ah_report PUBLIC ${PLPLOT_INCLUDE_DIRS})
find_library(AH_PLPLOT_LIBRARY NAMES plplot HINTS ${PLPLOT_LIBRARY_DIRS} REQUIRED)
get_filename_component(AH_PLPLOT_REAL "${AH_PLPLOT_LIBRARY}" REALPATH)
get_filename_component(AH_PLPLOT_FILE "${AH_PLPLOT_REAL}" NAME)
string(REGEX MATCH "^lib[^.]+\\.so\\.[0-9]+" AH_PLPLOT_SONAME "${AH_PLPLOT_FILE}")
if(NOT AH_PLPLOT_SONAME)
  set(AH_PLPLOT_SONAME "${AH_PLPLOT_FILE}")
endif()
set_property(SOURCE ${CMAKE_SOURCE_DIR}/src/report/plot_dl.c APPEND PROPERTY
  COMPILE_DEFINITIONS AH_PLPLOT_SONAME="${AH_PLPLOT_SONAME}" AH_PLPLOT_PATH="${AH_PLPLOT_REAL}")
target_compile_definitions(ah_report PUBLIC AH_HAVE_PLOT=1)
# The Lua boundary: the only layer that sees the Lua headers.
ah_layer(script ah_report ${LUA_LIBRARIES} Threads::Threads)
target_include_directories(ah_script PRIVATE ${LUA_INCLUDE_DIR})
# The source tree's lua/ is used only by programs that run from this build tree (tests, a
# developer's build/airhybrid); an installed copy finds PREFIX/share/airhybrid/lua beside it.
get_filename_component(AH_REAL_BINARY_DIR "${CMAKE_BINARY_DIR}" REALPATH)
target_compile_definitions(ah_script PRIVATE AH_SOURCE_LUA_DIR="${CMAKE_SOURCE_DIR}/lua"
  AH_BUILD_DIR="${AH_REAL_BINARY_DIR}")

# The Lua module for a stock Lua 5.4 (src/script/script_rock.c): the script layer once more,
# linked without liblua, whose symbols the interpreter provides (Debian's lua5.4 has Lua
# linked in statically: a second copy in the module would be a second VM).  Not with the
# sanitizers, whose runtime must come first in the process and cannot in lua5.4.
if(NOT AH_SANITIZE AND NOT AH_FUZZ)
  file(GLOB AH_SCRIPT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/script/*.c)
  add_library(airhybrid_core MODULE ${AH_SCRIPT_SOURCES})
  set_target_properties(airhybrid_core PROPERTIES PREFIX "" OUTPUT_NAME core
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/rock/airhybrid)
  target_include_directories(airhybrid_core PRIVATE ${CMAKE_SOURCE_DIR}/src/script
    ${LUA_INCLUDE_DIR})
  target_link_libraries(airhybrid_core PRIVATE ah_report Threads::Threads)
  target_compile_definitions(airhybrid_core PRIVATE AH_VERSION="${PROJECT_VERSION}")
endif()
if(AH_ROCK)
  set(AH_ROCK_LIBDIR "lib" CACHE PATH "where airhybrid/core.so goes (LuaRocks' LIBDIR)")
  set(AH_ROCK_LUADIR "lua" CACHE PATH "where airhybrid/*.lua go (LuaRocks' LUADIR)")
  install(TARGETS airhybrid_core LIBRARY DESTINATION ${AH_ROCK_LIBDIR}/airhybrid)
  install(DIRECTORY lua/airhybrid DESTINATION ${AH_ROCK_LUADIR})
  return()
endif()

# Design studies: points, shards, workers, the study's CSV (no Lua: the script layer's API).
ah_layer(study ah_script)
# The command line.
ah_layer(cli ah_study)
add_executable(airhybrid src/cli/main.c)
target_link_libraries(airhybrid PRIVATE ah_cli)

# The man page, generated from the program's --help after every link (tools/mkman.sh).
add_custom_command(TARGET airhybrid POST_BUILD
  COMMAND sh ${CMAKE_SOURCE_DIR}/tools/mkman.sh $<TARGET_FILE:airhybrid>
    ${CMAKE_BINARY_DIR}/airhybrid.1 ${PROJECT_VERSION}
  COMMENT "Generating airhybrid.1 from airhybrid --help" VERBATIM)

# `cmake --install build --prefix P`: the program, its Lua library (with the LuaLS
# annotations), the shipped scenarios, the docs and the man page (docs/install.md).
include(GNUInstallDirs)
install(TARGETS airhybrid RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY lua/ DESTINATION ${CMAKE_INSTALL_DATADIR}/airhybrid/lua)
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/airhybrid/scenarios)
install(FILES README.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${CMAKE_BINARY_DIR}/airhybrid.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

enable_testing()
add_subdirectory(tests)
# The sandbox's tests and the bad-input corpus (tests/bad), and the fuzz targets under AH_FUZZ
# (tests/fuzz).  The watchdog of the script budgets is a thread.
add_subdirectory(tests/bad)
if(AH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
