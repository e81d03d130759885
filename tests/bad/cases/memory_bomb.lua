-- a memory bomb: strings that double
-- args: --memory-limit 64
-- expect-exit: 1
-- expect-message: memory_bomb.lua:8: the script reached its memory ceiling of 64 MiB (--memory-limit MIB changes it)
local t, s = {}, "x"
for i = 1, 40 do
    t[i] = s
    s = s .. s
end
