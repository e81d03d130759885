-- lua runaway
-- command: lua
-- args: --time-budget 0.5
-- expect-exit: 1
-- expect-message: lua_runaway.lua:7: the script exceeded its time budget of 0.5 s
-- airhybrid lua with a budget
while true do end
