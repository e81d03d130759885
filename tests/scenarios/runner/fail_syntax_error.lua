-- Must fail: this file does not parse.
return { name = "syntax_error", expect = { distance_m = { 1, abs = 1 } } ]
