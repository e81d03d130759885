-- a bytecode chunk from a file
-- expect-exit: 1
-- expect-message: refused to load
-- expect-message: _chunk.luac
-- expect-message: precompiled (binary) chunks are not allowed, only Lua source text
dofile("_chunk.luac")
