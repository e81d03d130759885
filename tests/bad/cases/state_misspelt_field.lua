-- a misspelt state field is refused with the nearest name, not read as nil (issue 11 item 23)
-- expect-exit: 1
-- expect-message: at t = 0.000 s the strategy failed: state_misspelt_field.lua:6: the strategy's state has no field "tank_pressur" (did you mean tank_pressure?)
local s = dofile("_base.lua")
s.strategy = function(st)
    if st.tank_pressur > 1e6 then return "motor", 1 end
    return "conventional", 1
end
return s
