-- a NUL in a dofile name is refused, not cut short (issue 11 item 5)
-- expect-exit: 1
-- expect-message: dofile: refused the name "_base.lua\0x": it holds a NUL byte
return dofile("_base.lua\0x")
