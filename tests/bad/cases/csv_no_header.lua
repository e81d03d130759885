-- csv no header
-- expect-exit: 1
-- expect-message: noheader.csv:1: no header: "0,0" is data
local s = dofile("_base.lua")
s.cycle = "noheader.csv"
return s
