-- A generator: a list of scenarios, named.
local short = dofile("_short.lua")
local a, b = short.conventional("list_a"), short.hybrid("list_b")
a.expect = { time_in_mode_s = { idle = { cycle = "idle_time_s", difference = { min = -0.1 } } } }
b.expect = { time_in_mode_s = { off = { cycle = "idle_time_s", difference = { min = -0.1 } } } }
return { a, b }
