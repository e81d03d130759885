-- misspelt friction
-- expect-exit: 1
-- expect-message: unknown field 'engine.friction.aa' (did you mean 'a'?)
local s = dofile("_base.lua")
s.engine.friction.aa = 1
return s
