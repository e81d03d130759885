-- The report's --signals names a signal the strategy did not log: refused, naming the option,
-- the name and the signals it logged; the report is not written.
-- args: --report signals_unknown_report --no-correct --signals lambda,demand_w
-- expect-exit: 2
-- expect-message: airhybrid run: --signals lambda,demand_w: the strategy of bad_base logged no signal 'demand_w'; it logged: demand_W, lambda
-- expect-absent: Report written
local s = dofile("_base.lua")
s.strategy = function(st)
    return "conventional", 1, { log = { lambda = 2.5, demand_W = st.power } }
end
return s
