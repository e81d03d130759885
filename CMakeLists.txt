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
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
if(AH_PLOT)
  pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
endif()

# The physics: pure functions over plain structs, no Lua, no I/O.
set(AH_CORE_SOURCES
  src/status.c src/text.c src/gas.c src/engine.c src/cylinder.c src/cycle.c
  src/cycle_motor.c src/cycle_pump.c src/cycle_fourstroke.c
  src/friction.c src/tank.c src/vehicle.c src/trace.c src/load.c
  src/driveline.c src/driver.c src/sim.c
)
add_library(ahcore STATIC ${AH_CORE_SOURCES})
target_include_directories(ahcore PUBLIC src)
target_link_libraries(ahcore PUBLIC m)

# The application: the Lua boundary, reports and the command line.
file(GLOB AH_APP_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/src/cli*.c ${CMAKE_SOURCE_DIR}/src/script*.c
  ${CMAKE_SOURCE_DIR}/src/report*.c)
add_library(ahapp STATIC ${AH_APP_SOURCES})
target_include_directories(ahapp PUBLIC src ${LUA_INCLUDE_DIR})
target_link_libraries(ahapp PUBLIC ahcore ${LUA_LIBRARIES} PkgConfig::JANSSON)
target_compile_definitions(ahapp PRIVATE AH_SOURCE_LUA_DIR="${CMAKE_SOURCE_DIR}/lua")
if(AH_PLOT)
  target_link_libraries(ahapp PUBLIC ahplot)
  target_compile_definitions(ahapp PUBLIC AH_HAVE_PLOT=1)
endif()
add_executable(airhybrid src/main.c)
target_link_libraries(airhybrid PRIVATE ahapp)

enable_testing()
add_subdirectory(tests)
if(AH_PLOT)
  add_library(ahplot STATIC src/plot.c)
  target_link_libraries(ahplot PUBLIC ahcore PkgConfig::PLPLOT)
endif()

# The sandbox's tests and the bad-input corpus (tests/bad), and the fuzz targets under AH_FUZZ
# (tests/fuzz).  The watchdog of the script budgets is a thread.
find_package(Threads REQUIRED)
target_link_libraries(ahapp PUBLIC Threads::Threads)
add_subdirectory(tests/bad)
if(AH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
