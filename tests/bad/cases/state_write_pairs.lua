-- the read-only state cannot be written through what pairs hands out (issue 11 item 3): the
-- iterator's state argument is nil, and the tables inside the state are read-only views
-- expect-exit: 1
-- expect-message: state_write_pairs.lua:9: the strategy's state is read-only: it assigned to s[1]
local s = dofile("_base.lua")
s.strategy = function(st)
    local _, t = pairs(st)
    if t ~= nil then t.mass = 1 end
    for k, v in pairs(st) do if k == "gear_ratios" then v[1] = 100 end end
    return "conventional", 1
end
return s
