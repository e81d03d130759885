-- dofile outside
-- expect-exit: 1
-- expect-message: dofile_outside.lua:5: refused to read '/etc/passwd': the sandbox reads only below
-- an absolute path
dofile("/etc/passwd")
