-- an expectation on a tank field of a car with no tank: the field is null (issue 13 item 7),
-- and the failure says why instead of blaming a non-finite number
-- command: test
-- expect-exit: 1
-- expect-message: tank_final_pressure_Pa has no value (null in the summary: the run has no tank)
local s = dofile("_base.lua")
s.engine.charging_valve = false
s.tank = nil
s.expect = { tank_final_pressure_Pa = { min = 1e5 } }
return s
