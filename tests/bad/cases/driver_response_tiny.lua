-- refused at load, not as the strategy's requested torque inf (issue 11 item 13)
-- expect-exit: 1
-- expect-message: driver.response_time = 1e-300 s is not allowed: a plausible value lies between 0.001 and 1000 s (or is 0)
-- expect-absent: at t =
local s = dofile("_base.lua")
s.driver = { response_time = 1e-300 }
return s
