-- Must fail: the car does move, so "never moves" fails, first at the end of the 11 s of idling
-- that open ECE-15 (the first step that ends moving, t = 11.1 s).
local s = dofile("_short.lua").conventional("predicate_fails")
s.expect = {
    { name = "never moves", each = function(row) return row.speed_mps == 0, row.speed_mps end },
    { name = "a check that raises", check = function(series) return series.no_such_column end },
}
return s
