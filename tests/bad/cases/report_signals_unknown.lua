-- report.signals names a signal the strategy did not log: refused once the run has logged its
-- signals, naming the file, the field, the name and the signals logged; no report written.
-- args: --report report_signals_unknown_report --no-correct
-- expect-exit: 2
-- expect-message: airhybrid run: report_signals_unknown.lua: report.signals: the strategy of bad_base logged no signal 'Lambda'; it logged: lambda
-- expect-absent: Report written
local s = dofile("_base.lua")
s.strategy = function()
    return "conventional", 1, { log = { lambda = 2.5 } }
end
s.report = { signals = { "Lambda" } }
return s
