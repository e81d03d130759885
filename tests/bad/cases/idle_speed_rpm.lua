-- a speed in rpm where rad/s is meant (issue 11 item 12)
-- expect-exit: 1
-- expect-message: engine.idle_speed = 800 rad/s is not allowed: a plausible value lies between 20 and 300 rad/s: did you mean 800 rpm = 83.7758 rad/s?
local s = dofile("_base.lua")
s.engine.idle_speed = 800
return s
