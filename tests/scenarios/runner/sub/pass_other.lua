-- The conventional car over ECE-15, compared with by ../pass_all_forms.lua: in a subdirectory,
-- to check the recursive search and that compare paths are relative to the comparing file.
-- Self-contained: the sandbox reads only this file's directory (and the Lua library).
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return {
    name = "other", engine = P.conventional_engine(), vehicle = P.vehicle(),
    cycle = airhybrid.cycles.ece15(), strategy = airhybrid.strategies.paper_conventional(),
    dt = 0.1,
    expect = { distance_m = { 1014.58, abs = 1 } },
}
