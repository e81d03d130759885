-- opening a file with io
-- expect-exit: 1
-- expect-message: io_open.lua:5: attempt to index a nil value (global 'io')
-- io.open
local f = io.open("/etc/passwd")
