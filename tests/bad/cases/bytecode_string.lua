-- bytecode string
-- expect-exit: 1
-- expect-message: bytecode_string.lua:5: load: refused a precompiled (binary) chunk
-- string.dump, then load
local f = load(string.dump(function() return 1 end))
