-- memory bomb rep
-- args: --memory-limit 64
-- expect-exit: 1
-- expect-message: memory_bomb_rep.lua:6: the script reached its memory ceiling of 64 MiB
-- string.rep through the string metatable
local s = ("x"):rep(100 * 1024 * 1024)
