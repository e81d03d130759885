-- LuaRocks: the airhybrid module for a stock Lua 5.4 (docs/install.md, "From a stock Lua").
--     luarocks make --tree TREE airhybrid-dev-1.rockspec
-- builds airhybrid.core (the C module: the engine, drive and report layers and the Lua
-- boundary) with CMake and installs it with the Lua files (airhybrid, airhybrid.cycles,
-- airhybrid.presets, airhybrid.strategies.*, the LuaLS annotations in airhybrid/types).
-- Needs a C compiler, CMake, the Lua 5.4 headers, jansson and PLplot (Debian: the packages of
-- .ci/packages).
rockspec_format = "3.0"
package = "airhybrid"
version = "dev-1"
source = {
    url = "git+file://.",
}
description = {
    summary = "Simulator of the hybrid pneumatic-combustion engine (Higelin, Charlet, Chamaillard)",
    detailed = [[
The engine, tank, vehicle and driveline models of airhybrid as a Lua module: the paper's
presets, the regulation cycles and cycle builders, the shipped strategies, the engine model
(envelopes, load solves, ideal cycles) and whole scenario runs, each scenario file in a
sandboxed state of its own unless trusted.  SI units throughout.]],
    license = "MIT",
    labels = { "simulation", "engine", "hybrid", "vehicle" },
}
dependencies = {
    "lua >= 5.4, < 5.5",
}
build = {
    type = "cmake",
    variables = {
        AH_ROCK = "ON",
        AH_ROCK_LIBDIR = "$(LIBDIR)",
        AH_ROCK_LUADIR = "$(LUADIR)",
        CMAKE_BUILD_TYPE = "Release",
        CMAKE_INSTALL_PREFIX = "$(PREFIX)",
        LUA_INCLUDE_DIR = "$(LUA_INCDIR)",
    },
}
