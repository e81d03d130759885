-- dofile dotdot
-- expect-exit: 1
-- expect-message: dofile_dotdot.lua:6: refused to read
-- expect-message: (it resolves to '
-- up and out with ..
dofile("../../../../../../../../etc/passwd")
