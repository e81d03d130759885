-- huge recursion
-- expect-exit: 1
-- expect-message: huge_recursion.lua:4: stack overflow
local function deeper(n) return 1 + deeper(n + 1) end
return deeper(1)
