-- broken Lua syntax: an unclosed table
-- expect-exit: 1
-- expect-message: syntax_error.lua:7: unexpected symbol near <eof>
local airhybrid = require "airhybrid"
return {
    name = "broken",
