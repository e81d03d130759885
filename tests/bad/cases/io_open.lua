-- opening a file with io
-- expect-exit: 1
-- expect-message: io_open.lua:5: io was removed by the sandbox: untrusted scripts cannot touch files or the interpreter (--trust lifts it)
-- io.open
local f = io.open("/etc/passwd")
