-- engine.friction as a list: the message names the fields it wants (issue 11 item 14)
-- expect-exit: 1
-- expect-message: engine.friction has a key 1 that is not a field name: its fields are a, b, c
local s = dofile("_base.lua")
s.engine.friction = { 0.776, 0.189, 0.0209 }
return s
