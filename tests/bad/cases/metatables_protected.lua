-- no metatable made in C can be reached to add a __gc (issue 11 item 1): before, the engine
-- model's was writable and a finaliser added there made the program hang at exit
-- expect-exit: 1
-- expect-message: every metatable is protected
-- expect-absent: not protected
local airhybrid = require "airhybrid"
local objects = { engine = airhybrid.engine_model(airhybrid.presets.engine()), os = os, string = "" }
for name, o in pairs(objects) do
    local mt = getmetatable(o)
    if type(mt) == "table" then
        rawset(mt, "__gc", function() while true do end end)
        error(name .. "'s metatable is not protected")
    end
end
error("every metatable is protected")
