-- In a directory whose name starts with '_': never loaded by `airhybrid test`.
error("tests/scenarios/runner/_hidden/boom.lua must not be loaded")
