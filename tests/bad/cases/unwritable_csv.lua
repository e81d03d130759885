-- an unwritable --csv path is refused before the simulation starts
-- args: --csv /nonexistent_dir_for_airhybrid/series.csv
-- expect-exit: 2
-- expect-message: /nonexistent_dir_for_airhybrid/series.csv
-- expect-absent: the simulation ran
-- expect-absent: at t =
local s = dofile("_base.lua")
s.strategy = function(st) print("the simulation ran") return "conventional", 1 end
return s
