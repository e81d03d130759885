-- not a table
-- expect-exit: 1
-- expect-message: a scenario file must return a table (it returned number)
return 42
