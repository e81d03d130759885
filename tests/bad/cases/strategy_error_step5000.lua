-- strategy error step5000
-- expect-exit: 1
-- expect-message: at t = 500.000 s the strategy failed: strategy_error_step5000.lua:8: the strategy's state has no field "no_such_field"; its fields are: charging_valve, clutch,
local s = dofile("_base.lua")
s.cycle = { time = { 0, 600 }, speed = { 0, 0 } }
s.strategy = function(st)
    if st.step < 5000 then return "off", 1 end
    return st.no_such_field + 1
end
return s
