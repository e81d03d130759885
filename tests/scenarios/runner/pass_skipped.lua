-- A scenario that skips itself, with the reason.
return { name = "skipped", expect = { skip = "nothing to run here (a test of skip)" } }
