-- the message blames max_speed, not idle_speed (issue 11 item 13)
-- expect-exit: 1
-- expect-message: engine.max_speed = 1 rad/s is not allowed
-- expect-absent: engine.idle_speed
local s = dofile("_base.lua")
s.engine.max_speed = 1
return s
