-- a scenario name that is not UTF-8 (a Latin-1 u-umlaut): refused at load, before it reaches
-- a figure, the HTML page or the JSON
-- expect-exit: 1
-- expect-message: is not allowed: 1 to 127 bytes of printable UTF-8 text are
local s = dofile("_base.lua")
s.name = "M\252nchen"
return s
