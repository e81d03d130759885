-- A scenario without expectations: reported as skipped, not run.
return dofile("_short.lua").conventional("no_expect")
