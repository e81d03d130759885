-- a compare target outside the allowed directories is refused as dofile would refuse it,
-- not run with its own directory allowed (issue 12 item 8)
-- command: test
-- expect-exit: 1
-- expect-message: compare = "../../lua/test_presets.lua": refused to read
-- expect-message: the sandbox reads only below
local s = dofile("_base.lua")
s.expect = { fuel_energy_J = { compare = "../../lua/test_presets.lua", ratio = { max = 2 } } }
return s
