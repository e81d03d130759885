-- The paper's hybrid scenario with a trivial strategy (one comparison, one return): for the
-- benchmark, so that the cost of the Lua call itself is visible.
local s = dofile("../../scenarios/paper_hybrid.lua")
s.name = "bench_trivial"
s.strategy = function(st)
    if st.speed < 0.01 and st.target_speed < 0.01 then return "off", 1 end
    return "conventional", 3
end
return s
