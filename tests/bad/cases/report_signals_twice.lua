-- report.signals names one signal twice: refused when the scenario loads, naming the entry
-- expect-exit: 1
-- expect-message: report_signals_twice.lua:8: report.signals[2] = "lambda" is not allowed: report.signals[1] names it already
local s = dofile("_base.lua")
s.strategy = function()
    return "conventional", 1, { log = { lambda = 2.5 } }
end
s.report = { signals = { "lambda", "lambda" } }
return s
