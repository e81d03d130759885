-- a NUL in a require name (issue 11 item 5)
-- expect-exit: 1
-- expect-message: require: refused the name "airhybrid\0x": it holds a NUL byte
return require("airhybrid\0x")
